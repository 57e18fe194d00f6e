//! A start-up guard for builds that target x86-64-v3 (`.cargo/config.toml`).
//!
//! Code compiled with `-C target-cpu=x86-64-v3` may use AVX2, FMA, BMI1/2, F16C, LZCNT and
//! MOVBE anywhere, `main`'s own prologue included, so a check written in Rust inside the
//! program cannot be trusted to run before the first such instruction: on an older CPU the
//! process would die with SIGILL before printing anything. The check is therefore written in
//! assembly (which the compiler does not touch) and registered in `.init_array`, which the C
//! runtime runs before `main` (the runtime and `std` are prebuilt for the baseline). On a CPU
//! without the features it prints one line naming them and how to rebuild, and exits with 1.
//!
//! A baseline build (no `avx2` target feature) compiles none of this: [`supported`] is then
//! always true. Only Linux on x86-64 needs and gets the guard (the targets tress builds for).

#[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx2"))]
std::arch::global_asm!(
    // eax = 1 when the CPU and the OS support everything x86-64-v3 adds, else 0.
    ".section .text.tress_cpu_has_v3,\"ax\",@progbits",
    ".globl tress_cpu_has_v3",
    ".type tress_cpu_has_v3,@function",
    "tress_cpu_has_v3:",
    "    push rbx",
    "    xor eax, eax",
    "    cpuid",
    "    cmp eax, 7",
    "    jb 2f",
    // Leaf 1, ecx: FMA (12), MOVBE (22), OSXSAVE (27), AVX (28), F16C (29).
    "    mov eax, 1",
    "    xor ecx, ecx",
    "    cpuid",
    "    and ecx, 0x38401000",
    "    cmp ecx, 0x38401000",
    "    jne 2f",
    // The OS saves the XMM and YMM state (XCR0 bits 1 and 2).
    "    xor ecx, ecx",
    "    xgetbv",
    "    and eax, 6",
    "    cmp eax, 6",
    "    jne 2f",
    // Leaf 7, ebx: BMI1 (3), AVX2 (5), BMI2 (8).
    "    mov eax, 7",
    "    xor ecx, ecx",
    "    cpuid",
    "    and ebx, 0x128",
    "    cmp ebx, 0x128",
    "    jne 2f",
    // Leaf 0x80000001, ecx: LZCNT (5).
    "    mov eax, 0x80000000",
    "    cpuid",
    "    cmp eax, 0x80000001",
    "    jb 2f",
    "    mov eax, 0x80000001",
    "    cpuid",
    "    test ecx, 0x20",
    "    jz 2f",
    "    mov eax, 1",
    "    pop rbx",
    "    ret",
    "2:",
    "    xor eax, eax",
    "    pop rbx",
    "    ret",
    ".size tress_cpu_has_v3, .-tress_cpu_has_v3",
    // The guard: returns when the CPU fits, else write(2, msg) and exit_group(1).
    ".section .text.tress_cpu_guard,\"ax\",@progbits",
    ".type tress_cpu_guard,@function",
    "tress_cpu_guard:",
    "    call tress_cpu_has_v3",
    "    test eax, eax",
    "    jz 3f",
    "    ret",
    "3:",
    "    mov eax, 1",
    "    mov edi, 2",
    "    lea rsi, [rip + tress_cpu_message]",
    "    mov edx, offset tress_cpu_message_len",
    "    syscall",
    "    mov eax, 231",
    "    mov edi, 1",
    "    syscall",
    "    ud2",
    ".size tress_cpu_guard, .-tress_cpu_guard",
    ".section .rodata.tress_cpu_message,\"a\",@progbits",
    "tress_cpu_message:",
    ".ascii \"tress: this build needs an x86-64-v3 CPU (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE) and this \"",
    ".ascii \"one lacks some of them; rebuild for the baseline with RUSTFLAGS=\\\"-C target-cpu=x86-64\\\" \"",
    ".ascii \"(docs/ARCHITECTURE.md, Build targets)\\n\"",
    ".set tress_cpu_message_len, . - tress_cpu_message",
    // Run by the C runtime before main (kept by the linker: .init_array is never collected).
    ".section .init_array,\"aw\"",
    ".balign 8",
    ".quad tress_cpu_guard",
    ".text",
);

#[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx2"))]
extern "C" {
    fn tress_cpu_has_v3() -> u32;
}

/// Whether this CPU runs what the build was compiled for. A binary calls it first thing in
/// `main` (the call also links the start-up guard in); by then the guard has already run.
pub fn supported() -> bool {
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx2"))]
    {
        // SAFETY: a leaf function in this file's assembly: cpuid/xgetbv only, saves rbx.
        unsafe { tress_cpu_has_v3() != 0 }
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx2")))]
    {
        true
    }
}

#[cfg(test)]
mod tests {
    /// The assembly's answer is std's feature detection of the same x86-64-v3 features.
    #[test]
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx2"))]
    fn the_assembly_agrees_with_std_feature_detection() {
        let std_says = is_x86_feature_detected!("avx")
            && is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2")
            && is_x86_feature_detected!("f16c")
            && is_x86_feature_detected!("lzcnt")
            && is_x86_feature_detected!("movbe")
            && is_x86_feature_detected!("xsave");
        assert_eq!(super::supported(), std_says);
        // This test runs at all, so the guard let the process start: the CPU must fit.
        assert!(std_says);
    }
}
