// Camera-space directions to object space (MV^T of the rigid model-view: also right for
// normals), for what is built in object space from a camera-space normal.

uniform mat3 u_view_to_object;
