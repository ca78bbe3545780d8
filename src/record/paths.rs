//! Entity paths (Rerun) and topics (MCAP): one set of names for both formats,
//! so a recording reads the same in either viewer.

/// Unmerged gas particles, 3D.
pub const GAS: &str = "world/gas";
/// Merged bodies (the paper's large dots), 3D, radius ∝ sqrt(particles).
pub const OBJECTS: &str = "world/objects";
/// Neighbour pairs feeling pressure only.
pub const PAIRS_PRESSURE: &str = "world/pairs/pressure";
/// Neighbour pairs feeling pressure and viscosity (approaching).
pub const PAIRS_VISCOUS: &str = "world/pairs/viscous";
/// Gravitational acceleration arrows.
pub const ACCEL_GRAVITY: &str = "world/accel/gravity";
/// Pressure acceleration arrows.
pub const ACCEL_PRESSURE: &str = "world/accel/pressure";
/// Viscous acceleration arrows.
pub const ACCEL_VISCOSITY: &str = "world/accel/viscosity";
/// Equatorial projection (Figs 1–6): gas.
pub const XY_GAS: &str = "xy/gas";
/// Equatorial projection: merged bodies.
pub const XY_OBJECTS: &str = "xy/objects";
/// Edge-on projection (Fig. 1c): gas.
pub const XZ_GAS: &str = "xz/gas";
/// Edge-on projection: merged bodies.
pub const XZ_OBJECTS: &str = "xz/objects";
/// The disc around the largest body, edge-on.
pub const DISC_EDGE_ON: &str = "disc/edge_on";
/// The disc, face-on.
pub const DISC_FACE_ON: &str = "disc/face_on";
/// Fragmentation events (text log).
pub const EVENTS: &str = "events";
/// Per-step summary for scripts: time, gas count, bodies with mass shares.
pub const SUMMARY: &str = "summary";
/// Scene parameters and calibration (a recording property / MCAP metadata).
pub const PARAMS: &str = "params";

/// Time series, each under `plots/`.
pub mod plots {
    /// Kinetic energy.
    pub const KINETIC: &str = "plots/energy/kinetic";
    /// Gravitational energy.
    pub const POTENTIAL: &str = "plots/energy/potential";
    /// Thermal-equivalent energy of the neighbour graph.
    pub const THERMAL: &str = "plots/energy/thermal_equivalent";
    /// Energy removed by mergers.
    pub const OFFSET: &str = "plots/energy/merger_offset";
    /// Work done by pressure.
    pub const WORK_PRESSURE: &str = "plots/energy/work_pressure";
    /// Work done by viscosity.
    pub const WORK_VISCOSITY: &str = "plots/energy/work_viscosity";
    /// Energy-budget residual / |E0|.
    pub const RESIDUAL: &str = "plots/errors/energy_budget_residual";
    /// Linear-momentum error.
    pub const MOMENTUM_ERROR: &str = "plots/errors/momentum";
    /// Angular-momentum error.
    pub const ANGULAR_MOMENTUM_ERROR: &str = "plots/errors/angular_momentum";
    /// Time step, code units.
    pub const DT: &str = "plots/timestep/dt";
    /// Object count.
    pub const OBJECT_COUNT: &str = "plots/objects/count";
    /// Largest object's share of the mass.
    pub const LARGEST_SHARE: &str = "plots/objects/largest_share";
    /// Largest pressure + viscous pair force.
    pub const MAX_PAIR_FORCE: &str = "plots/forces/max_pair_force";
    /// Mean interacting neighbours per body.
    pub const MEAN_NEIGHBOURS: &str = "plots/forces/mean_neighbours";
    /// Disc thickness / diameter.
    pub const DISC_THICKNESS: &str = "plots/disc/thickness_ratio";
    /// Disc members.
    pub const DISC_MEMBERS: &str = "plots/disc/members";
}

/// Timeline of steps (sequence).
pub const TIMELINE_STEP: &str = "step";
/// Timeline of simulated time in free-fall times (stored as a duration whose
/// "seconds" are t_ff).
pub const TIMELINE_TFF: &str = "t_ff";
