//! Save → load of network weights through safetensors is bit-exact; a wrong shape or a missing
//! tensor is rejected naming the tensor; the same seed gives bit-identical networks and samples.

mod common;

use common::*;
use learn::nn::{Activation, Mlp};
use learn::replay_buffer::{Batch, ReplayBuffer};
use learn::tensor_io::{load_tensors, save_tensors};

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("d2pc-learn-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn round_trip_is_bit_exact() {
    let mut r = rng(5);
    let a = Mlp::<f32>::new(&[17, 256, 256, 6], Activation::Relu, Activation::Tanh, &mut r);
    let path = tmp("actor.safetensors");
    save_tensors(&path, &a.tensors("actor"), None).unwrap();
    let mut b = Mlp::<f32>::zeros(&[17, 256, 256, 6], Activation::Relu, Activation::Tanh);
    load_tensors(&path, &mut b.tensors_mut("actor")).unwrap();
    assert!(a.params().iter().zip(b.params()).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn wrong_shape_names_the_tensor_and_leaves_the_network() {
    let mut r = rng(6);
    let a = Mlp::<f32>::new(&[4, 8, 2], Activation::Relu, Activation::Identity, &mut r);
    let path = tmp("q.safetensors");
    save_tensors(&path, &a.tensors("q1"), None).unwrap();
    let mut b = Mlp::<f32>::zeros(&[4, 9, 2], Activation::Relu, Activation::Identity);
    let err = load_tensors(&path, &mut b.tensors_mut("q1")).unwrap_err().to_string();
    assert!(err.contains("q1.0.weight") && err.contains("[8, 4]") && err.contains("[9, 4]"), "{err}");
    assert!(b.params().iter().all(|&p| p == 0.0));
    let mut c = Mlp::<f32>::zeros(&[4, 8, 2], Activation::Relu, Activation::Identity);
    let err = load_tensors(&path, &mut c.tensors_mut("q2")).unwrap_err().to_string();
    assert!(err.contains("q2.0.weight") && err.contains("missing"), "{err}");
}

#[test]
fn corrupt_file_is_a_clear_error() {
    let path = tmp("corrupt.safetensors");
    std::fs::write(&path, b"not a tensor file at all").unwrap();
    let mut b = Mlp::<f32>::zeros(&[4, 8, 2], Activation::Relu, Activation::Identity);
    let err = load_tensors(&path, &mut b.tensors_mut("q1")).unwrap_err().to_string();
    assert!(err.contains("not a valid safetensors file"), "{err}");
}

#[test]
fn same_seed_same_bits() {
    let make = || {
        let mut r = rng(42);
        let net = Mlp::<f32>::new(&[11, 32, 3], Activation::Relu, Activation::Tanh, &mut r);
        let mut buf = ReplayBuffer::new(2, 1, 64).unwrap();
        for i in 0..64 {
            buf.push(&[i as f32, 1.0], &[0.5], 1.0, &[0.0, 0.0], false).unwrap();
        }
        let mut batch = Batch::default();
        buf.sample_into(32, &mut r, &mut batch);
        (net.params().iter().map(|p| p.to_bits()).collect::<Vec<_>>(), batch.indices)
    };
    assert_eq!(make(), make());
}
