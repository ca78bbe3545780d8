//! Code units: G = 1, M = 1, R0 = 1. The free-fall time of the initial uniform
//! sphere, t_ff = sqrt(3π / (32 G ρ0)) with ρ0 = 3M / (4π R0³), is π / (2√2).

/// Free-fall time of the initial uniform sphere in code units (≈ 1.1107).
pub const T_FF: f64 = std::f64::consts::PI / (2.0 * std::f64::consts::SQRT_2);

/// Converts free-fall times to code units.
pub fn tff_to_code(t_tff: f64) -> f64 {
    t_tff * T_FF
}

/// Converts code units to free-fall times.
pub fn code_to_tff(t: f64) -> f64 {
    t / T_FF
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_fall_time_of_unit_sphere() {
        let rho0 = 3.0 / (4.0 * std::f64::consts::PI);
        let t = (3.0 * std::f64::consts::PI / (32.0 * rho0)).sqrt();
        assert!((t - T_FF).abs() < 1e-14);
        assert!((T_FF - 1.1107).abs() < 1e-4);
    }
}
