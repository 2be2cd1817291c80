//! The replay buffer samples the stored range uniformly (a chi-square bound), keeps the newest
//! data on wrap-around, rejects bad input, and costs no more than 10% over its raw arrays.

mod common;

use common::*;
use learn::replay_buffer::{Batch, ReplayBuffer};

#[test]
fn sampling_is_uniform_over_the_stored_range() {
    let mut buf = ReplayBuffer::new(1, 1, 100).unwrap();
    for i in 0..50 {
        buf.push(&[i as f32], &[0.0], 0.0, &[0.0], false).unwrap();
    }
    let mut r = rng(11);
    let mut batch = Batch::default();
    let mut counts = vec![0usize; 50];
    let draws = 200;
    for _ in 0..draws {
        buf.sample_into(256, &mut r, &mut batch);
        for (k, &i) in batch.indices.iter().enumerate() {
            assert!(i < 50);
            assert_eq!(batch.obs[k], i as f32);
            counts[i] += 1;
        }
    }
    let expected = (draws * 256) as f64 / 50.0;
    let chi2: f64 = counts.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
    // 49 degrees of freedom: the 99.9% quantile is 85.4.
    assert!(chi2 < 85.4, "chi-square {chi2} over 49 dof");
}

#[test]
fn wrap_around_keeps_the_newest() {
    let mut buf = ReplayBuffer::new(2, 1, 10).unwrap();
    for i in 0..25 {
        let v = i as f32;
        buf.push(&[v, -v], &[v], v, &[v + 1.0, 0.0], i % 3 == 0).unwrap();
    }
    assert_eq!(buf.len(), 10);
    let mut stored: Vec<f32> = (0..10).map(|i| buf.get(i).0[0]).collect();
    stored.sort_by(f32::total_cmp);
    assert_eq!(stored, (15..25).map(|i| i as f32).collect::<Vec<_>>());
    for i in 0..10 {
        let (s, a, r, s2, d) = buf.get(i);
        assert_eq!((s[1], a[0], r, s2[0], d), (-s[0], s[0], s[0], s[0] + 1.0, (s[0] as usize) % 3 == 0));
    }
}

#[test]
fn bad_transitions_are_rejected() {
    let mut buf = ReplayBuffer::new(3, 2, 10).unwrap();
    let err = buf.push(&[0.0; 2], &[0.0; 2], 0.0, &[0.0; 3], false).unwrap_err().to_string();
    assert!(err.contains("observation") && err.contains("expected 3"), "{err}");
    assert!(buf.push(&[0.0; 3], &[f32::NAN, 0.0], 0.0, &[0.0; 3], false).is_err());
    assert!(buf.push(&[0.0; 3], &[0.0; 2], f32::INFINITY, &[0.0; 3], false).is_err());
    assert!(buf.is_empty());
}

#[test]
fn memory_is_within_ten_percent_of_the_raw_arrays() {
    let (od, ad) = (376, 17);
    let buf = ReplayBuffer::with_default_capacity(od, ad).unwrap();
    let cap = buf.capacity();
    assert_eq!(cap, 1_000_000);
    let raw = 4 * cap * (2 * od + ad + 2);
    assert!(buf.memory_bytes() as f64 <= 1.1 * raw as f64, "{} vs raw {raw}", buf.memory_bytes());
}
