#!/usr/bin/python3
"""Read every pixel of an EXR sequence with OpenImageIO (the peer reader of
scripts/bench-e2e.sh): python3 scripts/oiio-read.py DIR [THREADS]"""
import glob, sys
import OpenImageIO as oiio
if len(sys.argv) > 2:
    oiio.attribute("threads", int(sys.argv[2]))
n = 0
for f in sorted(glob.glob(sys.argv[1] + "/*.exr")):
    inp = oiio.ImageInput.open(f)
    px = inp.read_image(oiio.HALF)
    inp.close()
    n += px.size
print(n)
