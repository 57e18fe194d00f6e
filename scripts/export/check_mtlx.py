#!/usr/bin/env python3
"""Checks tress's MaterialX exports with MaterialX itself: each document validates with the
standard libraries loaded, and MaterialX's GLSL shader generator generates code for each
material. Usage: check_mtlx.py FILE.mtlx..."""
import os
import sys

import MaterialX as mx
from MaterialX import PyMaterialXGenGlsl as mx_gen_glsl
from MaterialX import PyMaterialXGenShader as mx_gen_shader


def check(path):
    libs = mx.createDocument()
    search = mx.getDefaultDataSearchPath()
    mx.loadLibraries(mx.getDefaultDataLibraryFolders(), search, libs)
    doc = mx.createDocument()
    mx.readFromXmlFile(doc, path)
    doc.importLibrary(libs)
    ok, message = doc.validate()
    if not ok:
        raise SystemExit(f"{path}: invalid MaterialX document:\n{message}")
    gen = mx_gen_glsl.GlslShaderGenerator.create()
    context = mx_gen_shader.GenContext(gen)
    context.registerSourceCodeSearchPath(search)
    context.registerSourceCodeSearchPath(mx.FileSearchPath(os.path.dirname(os.path.abspath(path))))
    materials = [n for n in doc.getMaterialNodes()]
    if not materials:
        raise SystemExit(f"{path}: no material")
    for m in materials:
        shader = gen.generate(m.getName(), m, context)
        pixel = shader.getSourceCode(mx_gen_shader.PIXEL_STAGE)
        if "void main" not in pixel:
            raise SystemExit(f"{path}: {m.getName()}: no pixel shader generated")
        # The generated fragment shader must compile too (the custom node's code included).
        import shutil, subprocess, tempfile
        if shutil.which("glslangValidator"):
            with tempfile.NamedTemporaryFile("w", suffix=".frag", delete=False) as f:
                f.write(pixel)
            r = subprocess.run(["glslangValidator", f.name], capture_output=True, text=True)
            os.unlink(f.name)
            if r.returncode != 0:
                raise SystemExit(f"{path}: {m.getName()}: the generated GLSL does not compile:\n{r.stdout}{r.stderr}")
        print(f"{os.path.basename(path)}: material {m.getName()} valid, GLSL generated ({len(pixel)} chars)")


if __name__ == "__main__":
    for p in sys.argv[1:]:
        check(p)
