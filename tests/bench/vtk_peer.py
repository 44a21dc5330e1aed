#!/usr/bin/python3
"""VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper) with shading on, as a peer for
exshade-render: same volume, resolution and sample distance. Prints one line:
'vtk frame_seconds=<median of N frames> first_seconds=<first frame, with setup>'.
Usage: vtk_peer.py INPUT (.nii/.nii.gz or raw with --raw X,Y,Z,offset,spacing) --res W,H --step S
       --lo L --hi H --eye X,Y,Z --lookat X,Y,Z --up X,Y,Z --fov DEG [--frames N] [--png OUT]"""
import argparse, statistics, time, sys
import vtk

ap = argparse.ArgumentParser()
ap.add_argument("input")
ap.add_argument("--raw")
ap.add_argument("--res", default="512,512")
ap.add_argument("--step", type=float, default=0.5)
ap.add_argument("--lo", type=float, required=True)
ap.add_argument("--hi", type=float, required=True)
ap.add_argument("--frames", type=int, default=5)
ap.add_argument("--png")
ap.add_argument("--eye")
ap.add_argument("--lookat")
ap.add_argument("--up")
ap.add_argument("--fov", type=float, default=30.0)
a = ap.parse_args()

if a.raw:
    x, y, z, off, sp = a.raw.split(",")
    r = vtk.vtkImageReader2()
    r.SetFileName(a.input)
    r.SetDataScalarTypeToUnsignedChar()
    r.SetDataExtent(0, int(x) - 1, 0, int(y) - 1, 0, int(z) - 1)
    r.SetHeaderSize(int(off))
    r.SetDataSpacing(float(sp), float(sp), float(sp))
    r.SetFileDimensionality(3)
    r.SetFileLowerLeft(1)  # rows as stored, like exshade (no flip)
else:
    r = vtk.vtkNIFTIImageReader()
    r.SetFileName(a.input)
r.Update()
img = r.GetOutput()
spacing = min(img.GetSpacing())

w, h = (int(v) for v in a.res.split(","))
mapper = vtk.vtkFixedPointVolumeRayCastMapper()
mapper.SetInputConnection(r.GetOutputPort())
mapper.SetAutoAdjustSampleDistances(0)
mapper.SetSampleDistance(a.step * spacing)
mapper.SetInteractiveSampleDistance(a.step * spacing)
mapper.SetImageSampleDistance(1.0)
mapper.SetNumberOfThreads(0) if hasattr(mapper, "SetNumberOfThreads") else None

# the same ramp exshade's relative presets use: transparent at lo, opaque from 35% of the way to hi
op = vtk.vtkPiecewiseFunction()
op.AddPoint(a.lo, 0.0)
op.AddPoint(a.lo + 0.15 * (a.hi - a.lo), 0.6)
op.AddPoint(a.lo + 0.35 * (a.hi - a.lo), 0.95)
op.AddPoint(a.hi, 1.0)
col = vtk.vtkColorTransferFunction()
col.AddRGBPoint(a.lo, 0.85, 0.78, 0.72)
col.AddRGBPoint(a.hi, 1.0, 0.98, 0.94)
prop = vtk.vtkVolumeProperty()
prop.SetScalarOpacity(op)
prop.SetColor(col)
prop.SetInterpolationTypeToLinear()
prop.ShadeOn()
prop.SetScalarOpacityUnitDistance(spacing)

vol = vtk.vtkVolume()
vol.SetMapper(mapper)
vol.SetProperty(prop)
ren = vtk.vtkRenderer()
ren.AddVolume(vol)
ren.SetBackground(1, 1, 1)
win = vtk.vtkRenderWindow()
win.SetOffScreenRendering(1)
win.AddRenderer(ren)
win.SetSize(w, h)
cam = ren.GetActiveCamera()
vec = lambda s: [float(v) for v in s.split(",")]
cam.SetPosition(*vec(a.eye))
cam.SetFocalPoint(*vec(a.lookat))
cam.SetViewUp(*vec(a.up))
cam.SetViewAngle(a.fov)
ren.ResetCameraClippingRange()

t = time.perf_counter()
win.Render()
first = time.perf_counter() - t
times = []
for i in range(a.frames):
    cam.Azimuth(0.01 if i % 2 == 0 else -0.01)  # a changed camera forces a full re-cast
    t = time.perf_counter()
    win.Render()
    times.append(time.perf_counter() - t)
if a.png:
    wi = vtk.vtkWindowToImageFilter()
    wi.SetInput(win)
    wi.Update()
    pw = vtk.vtkPNGWriter()
    pw.SetFileName(a.png)
    pw.SetInputConnection(wi.GetOutputPort())
    pw.Write()
print("vtk frame_seconds=%.4f first_seconds=%.4f" % (statistics.median(times), first))
