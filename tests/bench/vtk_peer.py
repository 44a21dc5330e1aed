#!/usr/bin/python3
"""VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper), as a peer for exshade-render: the
same volume, resolution, camera and sample distance. Runs off screen (under xvfb-run).
Prints one line:
  vtk threads=<what the mapper reports> first_seconds=<first frame: VTK builds its gradient and
  min-max structures inside it> frame_seconds=<median of N later frames, each re-cast>
Usage: vtk_peer.py INPUT (.nii/.nii.gz, or raw with --raw X,Y,Z,offset,spacing) --res W,H
       --step MM --eye X,Y,Z --lookat X,Y,Z --up X,Y,Z --fov DEG
       --ramp vtk | --ramp exshade --lo L --hi H   [--shade on|off] [--threads N] [--frames N] [--png OUT]
--ramp vtk: VTK's setup of issue 9 (opacity 0 up to 40, rising to 0.6 at 120 and above; grey
0.55 at 40 to white at 120). --ramp exshade: exshade's mri-brain preset on the stack's frame
(opacity 0 at lo, 0.6 at 15%, 0.95 at 35%, 1 at hi; its colours). --threads: the mapper's thread
count (default: every core); the count VTK reports back is printed, not assumed."""
import argparse, os, statistics, time
import vtk

ap = argparse.ArgumentParser()
ap.add_argument("input")
ap.add_argument("--raw")
ap.add_argument("--res", default="512,512")
ap.add_argument("--step", type=float, required=True, help="sample distance, world units (mm)")
ap.add_argument("--ramp", choices=("vtk", "exshade"), required=True)
ap.add_argument("--lo", type=float)
ap.add_argument("--hi", type=float)
ap.add_argument("--shade", choices=("on", "off"), default="on")
ap.add_argument("--threads", type=int, default=os.cpu_count())
ap.add_argument("--frames", type=int, default=5)
ap.add_argument("--png")
ap.add_argument("--eye", required=True)
ap.add_argument("--lookat", required=True)
ap.add_argument("--up", required=True)
ap.add_argument("--fov", type=float, required=True)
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
spacing = min(r.GetOutput().GetSpacing())

w, h = (int(v) for v in a.res.split(","))
mapper = vtk.vtkFixedPointVolumeRayCastMapper()
mapper.SetInputConnection(r.GetOutputPort())
mapper.SetAutoAdjustSampleDistances(0)
mapper.SetSampleDistance(a.step)
mapper.SetInteractiveSampleDistance(a.step)
mapper.SetImageSampleDistance(1.0)
mapper.SetNumberOfThreads(a.threads)

op = vtk.vtkPiecewiseFunction()
col = vtk.vtkColorTransferFunction()
if a.ramp == "vtk":
    op.AddPoint(40.0, 0.0)
    op.AddPoint(120.0, 0.6)
    col.AddRGBPoint(40.0, 0.55, 0.55, 0.55)
    col.AddRGBPoint(120.0, 1.0, 1.0, 1.0)
else:
    rel = lambda u: a.lo + u * (a.hi - a.lo)
    for u, al, c in ((0.0, 0.0, (0.85, 0.78, 0.72)), (0.15, 0.6, (0.92, 0.86, 0.80)),
                     (0.35, 0.95, (0.96, 0.92, 0.86)), (1.0, 1.0, (1.0, 0.98, 0.94))):
        op.AddPoint(rel(u), al)
        col.AddRGBPoint(rel(u), *c)
prop = vtk.vtkVolumeProperty()
prop.SetScalarOpacity(op)
prop.SetColor(col)
prop.SetInterpolationTypeToLinear()
prop.SetShade(1 if a.shade == "on" else 0)
prop.SetScalarOpacityUnitDistance(spacing)  # opacity per voxel, as exshade's transfer functions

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
print("vtk threads=%d first_seconds=%.4f frame_seconds=%.4f" % (mapper.GetNumberOfThreads(), first, statistics.median(times)))
