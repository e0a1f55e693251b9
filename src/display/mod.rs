//! Display (report §3.5; DESIGN §3 "Vertex radiosity"): the vector irradiance map, vertex
//! radiosity, software rendering and exports (PNG/EXR/HDR images, PLY/glTF meshes, CSV).
//!
//! Not built yet: the issues on transport and on the vector irradiance map fill this module.
