%YAML:1.0
---
# A 118 mm pipe run for pipelines/pipe-inspection.sh: the sensor moves at 150 mm/s (5 mm per
# ring at 30 fps); chainage s = axial position from the camera at the first frame (mm).
# Two dents and an oval stretch at known chainages (laserscenesrc scene file, docs/elements/
# laserscenesrc.md): the report must find them there. The stretch's ovality rises and falls over
# 15 mm at each end (a smooth deformation: an abrupt one would be a 1.2 mm step in the wall).
scene: pipe
speed: 150
pipe-radius: 59
dents:
  - { depth_mm: 2.5, angle_deg: 140, width_mm: 30, length_mm: 20, position_mm: 180 }
  - { depth_mm: 1.5, angle_deg: 300, width_mm: 24, length_mm: 16, position_mm: 250 }
oval-stretches:
  - { ovality: 0.04, angle_deg: 30, start_mm: 290, end_mm: 380, taper_mm: 15 }
