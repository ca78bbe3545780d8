//! The k-d tree finds exactly the brute force's neighbour pairs and nearest
//! distances, ties included, on random, clumped and lattice sets, for k = 1…4.

use glam::DVec3;
use larson::physics::bodies::Bodies;
use larson::physics::forces::neighbours::{brute_force_pairs, tree_pairs, NeighbourScratch};
use larson::physics::initial::{plummer, rotating_sphere};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn both(b: &Bodies, k: usize) {
    let mut s = NeighbourScratch::default();
    let (mut p1, mut n1, mut p2, mut n2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    brute_force_pairs(b, k, &mut s, &mut p1, &mut n1);
    tree_pairs(b, k, &mut s, &mut p2, &mut n2);
    assert_eq!(p1, p2, "k = {k}, N = {}", b.len());
    assert_eq!(
        n1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        n2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        "nearest, k = {k}, N = {}",
        b.len()
    );
}

/// Clumps: a few tight groups (1e-6 across) inside a sphere, as a
/// fragmenting cloud makes.
fn clumped(n: usize, seed: u64) -> Bodies {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut b = Bodies::default();
    let centres: Vec<DVec3> = (0..5)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5)
        .collect();
    for i in 0..n {
        let c = centres[i % centres.len()];
        let scale = if i % 3 == 0 { 1e-6 } else { 1e-2 };
        let d = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
        b.push(i as u32, 1.0 / n as f64, c + d * scale, DVec3::ZERO, 1);
    }
    b
}

/// A cubic lattice: every body has six neighbours at one distance, and rows of
/// equal x, so every choice is a tie broken by index.
fn lattice(side: usize) -> Bodies {
    let mut b = Bodies::default();
    for i in 0..side {
        for j in 0..side {
            for l in 0..side {
                let id = b.len() as u32;
                let p = DVec3::new(i as f64, j as f64, l as f64) * 0.125;
                b.push(id, 1.0, p, DVec3::ZERO, 1);
            }
        }
    }
    b
}

#[test]
fn the_tree_finds_the_brute_force_pairs_on_random_clumped_and_tied_sets() {
    for k in 1..=4 {
        for seed in 0..5 {
            both(&rotating_sphere(150, 0.3, seed, 0.0), k);
            both(&plummer(300, seed), k);
            both(&clumped(200, seed), k);
        }
        both(&lattice(5), k);
        both(&rotating_sphere(2, 0.3, 1, 0.0), k);
        both(&rotating_sphere(3, 0.3, 1, 0.0), k);
    }
}
