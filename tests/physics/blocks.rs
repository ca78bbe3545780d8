//! Individual (block) time steps, as a measurement: each body's own step
//! from the global criteria, whose minimum is the global step to the bit,
//! along a run of the paper's cloud.

use larson::physics::timestep::{adaptive, block_levels, per_body};
use larson::{InitialConditions, Params, Simulation};

#[test]
fn the_bodies_own_steps_have_the_global_step_as_their_minimum_along_a_run() {
    let mut sim = Simulation::new(Params::default(), InitialConditions::Sphere).unwrap();
    let control = sim.params().step_control;
    let mut checked = 0;
    let mut saved = false;
    while sim.time_tff() < 4.0 {
        let h = per_body(sim.bodies(), sim.field(), &control);
        let (global, _) = adaptive(sim.bodies(), sim.field(), &control);
        assert_eq!(h.len(), sim.bodies().len());
        let min = h.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(min.to_bits(), global.to_bits(), "step {}", sim.step_count());
        let levels = block_levels(&h, 20);
        assert_eq!(levels.counts.iter().sum::<usize>(), h.len());
        assert!(levels.work_ratio > 0.0 && levels.work_ratio <= 1.0);
        saved |= levels.work_ratio < 0.5;
        checked += 1;
        sim.step(f64::INFINITY).unwrap();
    }
    assert!(checked > 100, "{checked} steps");
    // After the collapse most bodies could take steps far longer than the
    // densest pair's.
    assert!(saved);
}

mod schemes {
    use larson::physics::params::TimeSteps;
    use larson::{InitialConditions, Params, Simulation};

    fn run(params: Params, ic: InitialConditions, t_end: f64) -> Simulation {
        let mut sim = Simulation::new(params, ic).unwrap();
        while sim.time() < t_end * (1.0 - 1e-12) {
            sim.step(t_end).unwrap();
        }
        sim
    }

    /// With every body's own step at least dt_max, every body is on level
    /// 0 and a cycle is the global step's kick-drift-kick: the same bits.
    #[test]
    fn with_every_body_on_one_level_a_cycle_is_the_global_step_to_the_bit() {
        let mut params = Params::default();
        params.step_control.dt_max = 1e-5;
        params.step_control.dt_min = 1e-12;
        let t_end = 2000.0 * 1e-5;
        let global = run(params.clone(), InitialConditions::Sphere, t_end);
        let block = run(
            Params {
                time_steps: TimeSteps::Block,
                ..params
            },
            InitialConditions::Sphere,
            t_end,
        );
        assert_eq!(global.step_count(), 2000);
        assert_eq!(block.step_count(), 2000);
        let counts = block.block_counts();
        assert_eq!(counts.substeps, 2000, "one substep a cycle: all on level 0");
        assert_eq!(counts.body_updates, 2000 * 150);
        assert_eq!(block.bodies(), global.bodies());
        assert_eq!(block.time().to_bits(), global.time().to_bits());
        let (g, b) = (global.diagnostics(), block.diagnostics());
        assert_eq!(
            b.energy_budget_residual.to_bits(),
            g.energy_budget_residual.to_bits()
        );
    }

    #[test]
    fn block_steps_refuse_what_they_cannot_combine_with_naming_the_reason() {
        use larson::physics::integrator::{Integrator, StepSize};
        let block = Params {
            time_steps: TimeSteps::Block,
            ..Params::default()
        };
        let cases = [
            (
                Params {
                    integrator: Integrator::Ias15,
                    ..block.clone().gravity_only()
                },
                "ias15",
            ),
            (
                Params {
                    integrator: Integrator::Rk4,
                    ..block.clone()
                },
                "rk4",
            ),
            (
                Params {
                    step_size: StepSize::Fixed(1e-3),
                    ..block.clone()
                },
                "--dt",
            ),
            (
                Params {
                    wall_radius: 1.0,
                    ..block.clone()
                },
                "wall",
            ),
        ];
        for (params, named) in cases {
            let err = Simulation::new(params, InitialConditions::Sphere)
                .expect_err("refused")
                .to_string();
            assert!(err.contains("--time-steps") && err.contains(named), "{err}");
        }
        // `auto` takes what it can: the global step at the paper's N, and
        // with an integrator block steps refuse.
        for (n, integrator, want) in [
            (150, Integrator::Auto, TimeSteps::Global),
            (1500, Integrator::Auto, TimeSteps::Block),
            (1500, Integrator::Rk4, TimeSteps::Global),
        ] {
            let sim = Simulation::new(
                Params {
                    n,
                    integrator,
                    time_steps: TimeSteps::Auto,
                    ..Params::default()
                },
                InitialConditions::Sphere,
            )
            .unwrap();
            assert_eq!(sim.params().time_steps, want, "N = {n}, {integrator:?}");
        }
    }

    /// The paper's cloud to 4 t_ff: block steps update the bodies far fewer
    /// times than the global step (`bench blocks` predicts 0.08 of them),
    /// and the run keeps its energy budget as the global one does.
    #[test]
    fn the_papers_cloud_takes_fewer_body_updates_in_block_steps() {
        let t_end = larson::physics::units::tff_to_code(4.0);
        let global = run(Params::default(), InitialConditions::Sphere, t_end);
        let block = run(
            Params {
                time_steps: TimeSteps::Block,
                ..Params::default()
            },
            InitialConditions::Sphere,
            t_end,
        );
        let updates_global = global.step_count() * 150;
        let ratio = block.block_counts().body_updates as f64 / updates_global as f64;
        let (g, b) = (global.diagnostics(), block.diagnostics());
        eprintln!(
            "updates {ratio:.3}; residual global {:.2e} block {:.2e}; momentum {:.2e} {:.2e}",
            g.energy_budget_residual, b.energy_budget_residual, g.momentum_error, b.momentum_error
        );
        assert!(ratio < 0.25, "block/global body updates {ratio:.3}");
        assert!(
            b.energy_budget_residual.abs() < 3.0 * g.energy_budget_residual.abs().max(1e-3),
            "block residual {:.2e} against global {:.2e}",
            b.energy_budget_residual,
            g.energy_budget_residual
        );
    }

    /// A checkpoint between cycles holds all a block run needs: resumed, it
    /// continues bit for bit. The neighbour choices are not stored: at
    /// N = 300 the search of the active bodies scans, at N = 4 000 it is the
    /// tree's.
    #[test]
    fn a_block_run_resumed_from_a_checkpoint_continues_bit_for_bit() {
        for n in [300, 4000] {
            let params = Params {
                n,
                time_steps: TimeSteps::Block,
                ..Params::default()
            };
            let mut sim = Simulation::new(params.clone(), InitialConditions::Sphere).unwrap();
            for _ in 0..3 {
                sim.step(f64::INFINITY).unwrap();
            }
            let cp = sim.checkpoint();
            let mut resumed = Simulation::from_checkpoint(&cp, params).unwrap();
            for _ in 0..3 {
                sim.step(f64::INFINITY).unwrap();
                resumed.step(f64::INFINITY).unwrap();
            }
            assert!(sim.block_counts().substeps > 6, "{:?}", sim.block_counts());
            assert_eq!(resumed.bodies(), sim.bodies(), "N = {n}");
            assert_eq!(resumed.time().to_bits(), sim.time().to_bits());
        }
    }
}
