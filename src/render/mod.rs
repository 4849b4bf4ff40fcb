//! What rendering is made of, independent of the scene file and of the back-end: the camera,
//! the Sobol sampler and the multi-jittered film positions, BSDFs and materials with their
//! textures, bump maps and ray cones, lights, their photon emission and the choice among them
//! by power, and the film with its outputs: the denoised preview ([`denoise`]) and the live
//! view in the tev viewer ([`tev`]).

pub mod bsdf;
pub mod bump;
pub mod camera;
pub mod cutout;
pub mod denoise;
pub mod emission;
pub mod film;
pub mod lanes;
pub mod light;
pub mod light_sampler;
pub mod material;
pub mod microfacet;
pub mod multijitter;
pub mod ray_cone;
pub mod sampler;
pub mod sampling;
pub mod sphere_light;
pub mod tev;
pub mod texture;
