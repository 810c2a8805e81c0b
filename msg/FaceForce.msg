# Force the bed exerts on one face of the plate, split into the part along the face's outward normal
# (bulldozing / bearing) and the part in the face's plane (friction). World frame, [N].
geometry_msgs/Vector3 normal
geometry_msgs/Vector3 tangential
