# Per-face contact forces the bed exerts on the plate, in the world frame (header.frame_id), [N].
# Faces are named in the plate frame: bottom (-z), top (+z), front (+x, the direction the plate is
# pushed horizontally), back (-x), left (+y), right (-y). The reduced-order terrain acts on the bottom
# face only; the DEM terrain fills every face.
std_msgs/Header header

FaceForce bottom
FaceForce top
FaceForce front
FaceForce back
FaceForce left
FaceForce right

float64 n_bottom     # [N] normal force on the bottom face (>= 0)
float64 f_friction   # [N] magnitude of the tangential force on the bottom face
float64 mu_eff       # [-] effective friction f_friction / n_bottom (paper eq. 3); NaN while n_bottom is ~0
