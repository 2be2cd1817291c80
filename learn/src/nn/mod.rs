//! Neural networks: the MLP, its activations and initialisation, the softmax heads, and the
//! fast critic evaluation on single-coordinate action variants.

mod activation;
mod coordinate_variants;
mod gemm;
mod heads;
mod init;
mod mlp;

pub use activation::Activation;
pub use coordinate_variants::{critic_on_coordinate_variants, critic_on_coordinate_variants_plain, VariantScratch};
pub use heads::{log_softmax_groups_backward, softmax_groups, softmax_groups_backward};
pub use init::{fill_uniform, linear_init_bound};
pub use mlp::{InferScratch, Mlp, MlpCache};
