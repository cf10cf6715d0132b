%YAML:1.0
---
# The default cone-laser sensor of laserscenesrc (gst-laser3d): 002 Table I, aligned.
# X_p = R_y(omega) R_x(phi) X_c + [t_x, t_y, t_z] (002 eq. 3-7). Table I's "projector fan angle
# 34.8 deg" is the full angle: the half angle alpha is 17.4 deg (seeds README). The prototype's
# calibrated misalignment (phi 1.0, omega 0.1 deg, t_x 1.4, t_y 0.8 mm) is left out; set the
# apex_offset_* / axis_tilt_* keys (or the cone-* properties) to render it.
cone_half_angle_deg: 17.4
base_distance_tz_mm: 76.3
apex_offset_tx_mm: 0.
apex_offset_ty_mm: 0.
axis_tilt_phi_deg: 0.
axis_tilt_omega_deg: 0.
