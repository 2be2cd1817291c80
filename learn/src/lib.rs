//! `learn`: the CPU learning stack of d2pc — small MLPs on faer with hand-written backward
//! passes, Adam, Polyak averaging, a replay buffer, seeded randomness and safetensors I/O.
//!
//! # Map
//! - [`nn`]: [`Mlp`](nn::Mlp) (batched forward/backward, features × batch columns), activations,
//!   PyTorch-style initialisation, the decomposed softmax head, and the fast critic evaluation on
//!   single-coordinate action variants that the decomposed losses need.
//! - [`adam`]: [`Adam`](adam::Adam) and the bounded scalar parameter used for `log α`.
//! - [`soft_update`]: Polyak averaging and copies of parameter vectors.
//! - [`replay_buffer`]: the preallocated struct-of-arrays transition buffer.
//! - [`rng`]: the one seeded generator type.
//! - [`tensor_io`]: safetensors save/load with shape, name and finiteness checks.
//! - [`settings`]: self-describing settings structs and the range checks of every configuration.
//! - [`real`]: the scalar trait (`f32` for training, `f64` for gradient checks).
//! - [`vector_isa`]: run-time choice of AVX-512 / AVX2 variants of the hot element-wise loops.
//! - [`bins`]: the `N`-bin grid of the decomposed policies; [`entropy`]: entropy with probability transfer.
//! - [`losses`]: every loss and critic target as a pure function with its gradient.
//! - [`components`]: trained networks with targets, twin critics, the decomposed Q network, the
//!   deterministic actor, exploration and QPC's β.
//! - [`algos`]: the [`Agent`](algos::Agent) interface and the eight algorithms, one file each.
//!
//! # Limitations
//! - CPU only. Parallelism: with `Par::rayon(n)` the twin critics run on threads of their own and
//!   the coordinate-variant sweep splits its states across threads; faer's `Par` inside the other
//!   products.
//! - Only dense layers with ReLU, tanh or identity activations.

pub mod adam;
pub mod algos;
pub mod bins;
pub mod components;
pub mod entropy;
pub mod error;
pub mod losses;
pub mod nn;
pub mod real;
pub mod replay_buffer;
pub mod rng;
pub mod settings;
pub mod soft_update;
pub mod tensor_io;
pub mod vector_isa;

pub use error::{Error, Result};

/// The commonly used items.
pub mod prelude {
    pub use crate::adam::{Adam, AdamConfig, BoundedScalar};
    pub use crate::nn::{Activation, InferScratch, Mlp, MlpCache, VariantScratch};
    pub use crate::real::Real;
    pub use crate::replay_buffer::{Batch, ReplayBuffer};
    pub use crate::rng::{seeded, SeededRng};
    pub use crate::soft_update::{hard_update, soft_update};
    pub use crate::{Error, Result};
    pub use faer::Par;
}
