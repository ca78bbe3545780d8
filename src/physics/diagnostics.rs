//! Diagnostics of every step: energies, the energy budget, momenta, neighbour
//! statistics and objects.
//!
//! The energy budget. Pressure is not conservative once neighbour pairs switch,
//! so K + W is not a constant of the motion; the budget
//!
//!   E_budget = K + W + E_merged − W_pressure − W_viscosity
//!
//! is, up to the integration error of gravity: W_pressure and W_viscosity are
//! the work those forces did (booked exactly from the kicks), and E_merged the
//! energy that mergers removed from K + W. The residual reported is
//! (E_budget − E0) / |E0| with E0 = K0 + W0.

use serde::{Deserialize, Serialize};

use crate::physics::timestep::Limiter;

/// Diagnostics after a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Steps taken.
    pub step: u64,
    /// Simulated time, t_ff.
    pub time_tff: f64,
    /// The step just taken, code units (0 before the first).
    pub dt: f64,
    /// What set the step.
    pub limiter: Limiter,
    /// Kinetic energy K = Σ ½ m v².
    pub kinetic: f64,
    /// Gravitational energy W.
    pub potential: f64,
    /// Thermal-equivalent energy of the current neighbour graph, Σ_pairs μ C²
    /// (half the pressure virial; = f α |W0| at t = 0 with f the calibration factor).
    pub thermal_equivalent: f64,
    /// Energy removed by mergers so far (the offset).
    pub energy_offset: f64,
    /// Work done by pressure so far.
    pub work_pressure: f64,
    /// Work done by viscosity so far (negative: it dissipates).
    pub work_viscosity: f64,
    /// (K + W + offset − work_pressure − work_viscosity − E0) / |E0|.
    pub energy_budget_residual: f64,
    /// Total linear momentum.
    pub momentum: [f64; 3],
    /// Total angular momentum, orbital + spin.
    pub angular_momentum: [f64; 3],
    /// |P − P0| / sqrt(M |W0|).
    pub momentum_error: f64,
    /// |L − L0| / |L0| (or / (sqrt(M |W0|) r_rms) for a non-rotating start).
    pub angular_momentum_error: f64,
    /// Mean interacting partners per body.
    pub mean_neighbours: f64,
    /// Bodies (gas particles and merged bodies).
    pub bodies: usize,
    /// Unmerged gas particles.
    pub gas: usize,
    /// Objects (bodies of at least `min_particles`).
    pub object_count: usize,
    /// The largest object's share of the total mass, 0–1.
    pub largest_share: f64,
    /// The largest pressure + viscous pair force.
    pub max_pair_force: f64,
}

/// Nothing measured yet (before the first step).
impl Default for Diagnostics {
    fn default() -> Self {
        Diagnostics {
            step: 0,
            time_tff: 0.0,
            dt: 0.0,
            limiter: Limiter::Maximum,
            kinetic: 0.0,
            potential: 0.0,
            thermal_equivalent: 0.0,
            energy_offset: 0.0,
            work_pressure: 0.0,
            work_viscosity: 0.0,
            energy_budget_residual: 0.0,
            momentum: [0.0; 3],
            angular_momentum: [0.0; 3],
            momentum_error: 0.0,
            angular_momentum_error: 0.0,
            mean_neighbours: 0.0,
            bodies: 0,
            gas: 0,
            object_count: 0,
            largest_share: 0.0,
            max_pair_force: 0.0,
        }
    }
}
