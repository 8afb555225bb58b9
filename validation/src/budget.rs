//! How large every study of the report is: one place that chooses each
//! section's sizes, for the full report (`Budget::full`, what
//! VALIDATION.md is made from) and the smoke run (`Budget::smoke`: every
//! scene at 16³ for a few steps, which checks the pipeline, not the
//! physics).

use ibrod::scene::Integrator;
use ibrod::studies::converge;

/// The grid of every scene in the smoke run.
pub const SMOKE_CELLS: usize = 16;

/// Sizes of the studies.
#[derive(Clone, Debug)]
pub struct Budget {
    /// Michell sweep: twists and end time (32³, ε = 0.1).
    pub michell_twists: String,
    pub michell_ratios: String,
    pub michell_end: f64,
    /// Figures 4, 5, 6 (64³, ε = 0.001) end time.
    pub shapes_end: f64,
    /// Figure 8 (64³, p = 5) ε values and end time.
    pub fig8_eps: String,
    pub fig8_end: f64,
    /// Figure 3 and Figure 9 end times.
    pub fig3_end: f64,
    pub fig9_end: f64,
    /// Convergence ladders: (rungs, end, δ width).
    pub ladders: Vec<(Vec<usize>, f64, Option<f64>)>,
    /// Override every scene's grid (the smoke test); None keeps the paper's.
    pub cells: Option<usize>,
    /// The open-rod section's sizes.
    pub open_rods: OpenRods,
    /// The driven-rod section's sizes.
    pub driven: Driven,
    /// Figures 6 and 9's crossings.
    pub crossings: Crossings,
    /// Table 4's ladder at t = 40 s.
    pub table4: Table4,
    /// Steric contact's scenes.
    pub contact: Contact,
    /// The Stokes limit and thermal fluctuations.
    pub microscale: Microscale,
    /// The DNA minicircle's MC and dynamics.
    pub dna_ring: DnaRing,
}

impl Budget {
    /// What VALIDATION.md is made from: about an hour on 2 CPU cores.
    pub fn full() -> Budget {
        Budget {
            michell_twists: "1..6".into(),
            michell_ratios: "1/3,2/3,1,3/2".into(),
            michell_end: 250.0,
            shapes_end: 200.0,
            fig8_eps: "0.1,0.25,0.325,0.4".into(),
            fig8_end: 150.0,
            fig3_end: 100.0,
            fig9_end: 400.0,
            ladders: vec![
                (vec![16, 32, 64], 2.0, Some(converge::REDUCED_DELTA_WIDTH)),
                (vec![32, 64, 128], 4.0, None),
            ],
            cells: None,
            open_rods: OpenRods::full(),
            driven: Driven::full(),
            crossings: Crossings::full(),
            table4: Table4::full(),
            contact: Contact::full(),
            microscale: Microscale::full(),
            dna_ring: DnaRing::full(),
        }
    }

    /// Every study at toy size (16³, a few steps): checks the pipeline,
    /// not the physics.
    pub fn smoke() -> Budget {
        Budget {
            michell_twists: "1,2".into(),
            michell_ratios: "3/2".into(),
            michell_end: 0.2,
            shapes_end: 0.2,
            fig8_eps: "0.1,0.4".into(),
            fig8_end: 0.2,
            fig3_end: 0.2,
            fig9_end: 0.2,
            ladders: vec![(vec![16, 32, 64], 0.1, Some(converge::REDUCED_DELTA_WIDTH))],
            cells: Some(SMOKE_CELLS),
            open_rods: OpenRods::smoke(),
            driven: Driven::smoke(),
            crossings: Crossings::smoke(),
            table4: Table4::smoke(),
            contact: Contact::smoke(),
            microscale: Microscale::smoke(),
            dna_ring: DnaRing::smoke(),
        }
    }
}

/// Sizes of the open-rod studies.
#[derive(Clone, Debug)]
pub struct OpenRods {
    /// Grid of the ζ_r rows (box = cells·h, rod length half the box).
    pub rot_cells: usize,
    /// Grids of the translational-drag rows, at the same h and rod.
    pub trans_cells: Vec<usize>,
    /// h of the drag rows, cm.
    pub h: f64,
    /// End times of twist-release, curl (and the earlier curl sample) and
    /// helix-rest; None keeps the scene's.
    pub twist_end: Option<f64>,
    /// Times at which the curl arc is fitted; the run goes to the last
    /// (the scene's own end is 4 s, where the arc is still closing).
    pub curl_times: Vec<f64>,
    pub helix_end: Option<f64>,
    /// Grids of the twist modes' length sweep (rod length half the box, at
    /// h; both Δs = c/2 and Δs = c).
    pub twist_sweep: Vec<usize>,
    /// Override the scenes' grids (smoke); None keeps them.
    pub cells: Option<usize>,
}

impl OpenRods {
    /// What VALIDATION.md is made from (a few minutes on 2 CPU cores).
    pub fn full() -> OpenRods {
        OpenRods {
            rot_cells: 32,
            trans_cells: vec![32, 64, 128],
            h: 0.25,
            twist_end: None,
            curl_times: vec![4.0, 10.0, 20.0, 40.0, 80.0, 120.0],
            helix_end: None,
            twist_sweep: vec![32, 64, 128],
            cells: None,
        }
    }

    /// Toy sizes: checks the pipeline, not the physics.
    pub fn smoke() -> OpenRods {
        OpenRods {
            rot_cells: 16,
            trans_cells: vec![16, 32],
            h: 0.25,
            twist_end: Some(0.1),
            curl_times: vec![0.05, 0.1],
            helix_end: Some(0.1),
            twist_sweep: vec![16],
            cells: Some(SMOKE_CELLS),
        }
    }
}

/// Sizes of the driven-rod studies.
#[derive(Clone, Debug)]
pub struct Driven {
    /// Override every scene's grid (smoke); None keeps them.
    pub cells: Option<usize>,
    /// End time of the 32³ settling runs, s.
    pub settle_end: f64,
    /// Grids of the rigid-mobility box trend, at h = 0.25 cm.
    pub box_cells: Vec<usize>,
    /// (L cm, cells) of the stiff rod's slenderness sweep at h = 0.25 cm,
    /// box = 4L.
    pub slender: Vec<(f64, usize)>,
    /// bend_modulus values of the flexible settling sweep.
    pub flex_bends: Vec<f64>,
    /// End time of each flexible run, s.
    pub flex_end: f64,
    /// bend = twist modulus of the whirl study's rod.
    pub whirl_modulus: f64,
    /// Motor rates of the growth-rate sweep on the scene's grid, rad/s.
    pub growth_rates: Vec<f64>,
    /// End time of each growth run, s.
    pub growth_end: f64,
    /// The coarser grid of the slenderness comparison (None: not run).
    pub coarse_cells: Option<usize>,
    pub coarse_rates: Vec<f64>,
    pub coarse_end: f64,
    /// Hysteresis legs (from, to) rad/s: whirl at `from` for
    /// `hysteresis_first` s, then slow the motor to `to` for
    /// `hysteresis_leg` s (run only where σ(to) < 0 was measured).
    pub hysteresis: Vec<(f64, f64)>,
    pub hysteresis_first: f64,
    pub hysteresis_leg: f64,
}

impl Driven {
    /// What VALIDATION.md is made from (minutes on 2 CPU cores).
    pub fn full() -> Driven {
        Driven {
            cells: None,
            settle_end: 10.0,
            box_cells: vec![32, 64, 128],
            slender: vec![(2.0, 32), (4.0, 64), (8.0, 128)],
            flex_bends: vec![0.1, 0.4, 1.6, 6.4, 25.6],
            flex_end: 40.0,
            whirl_modulus: 10.0,
            growth_rates: vec![0.5, 1.0, 1.25, 1.5, 2.0, 3.0],
            growth_end: 60.0,
            coarse_cells: Some(16),
            coarse_rates: vec![0.2, 0.3, 0.4],
            coarse_end: 80.0,
            hysteresis: vec![(3.0, 1.25), (3.0, 0.5)],
            hysteresis_first: 40.0,
            hysteresis_leg: 60.0,
        }
    }

    /// Toy sizes: checks the pipeline, not the physics.
    pub fn smoke() -> Driven {
        Driven {
            cells: Some(SMOKE_CELLS),
            settle_end: 0.1,
            box_cells: vec![16],
            slender: vec![(2.0, 32)],
            flex_bends: vec![0.1, 1.6],
            flex_end: 0.1,
            whirl_modulus: 10.0,
            growth_rates: vec![0.5, 3.0],
            growth_end: 0.5,
            coarse_cells: None,
            coarse_rates: vec![],
            coarse_end: 0.5,
            hysteresis: vec![(3.0, 0.5)],
            hysteresis_first: 0.2,
            hysteresis_leg: 0.2,
        }
    }
}

/// Sizes of the section.
#[derive(Clone, Debug)]
pub struct Crossings {
    pub fig6_end: f64,
    pub fig9_end: f64,
    /// Override the grid (the smoke test).
    pub cells: Option<usize>,
}

impl Crossings {
    /// Figure 6 to 100 s (its crossing is at 68.7 s), Figure 9 to 200 s
    /// (the paper's crossed by 136 s): about 25 min on 2 cores.
    pub fn full() -> Crossings {
        Crossings {
            fig6_end: 100.0,
            fig9_end: 200.0,
            cells: None,
        }
    }

    pub fn smoke() -> Crossings {
        Crossings {
            fig6_end: 0.1,
            fig9_end: 0.1,
            cells: Some(SMOKE_CELLS),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Table4 {
    pub rungs: Vec<usize>,
    pub end: f64,
    /// δ width for every rung (None: the scenes' h₆₄).
    pub delta_width: Option<f64>,
    /// Earlier comparison times of the 4-point ladder.
    pub at: Vec<f64>,
}

impl Table4 {
    pub fn full() -> Table4 {
        Table4 {
            rungs: vec![32, 64, 128],
            end: 40.0,
            delta_width: None,
            at: vec![5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0],
        }
    }

    pub fn smoke() -> Table4 {
        Table4 {
            rungs: vec![16, 32, 64],
            end: 0.1,
            delta_width: Some(converge::REDUCED_DELTA_WIDTH),
            at: vec![0.04, 0.06],
        }
    }
}

/// Sizes of the contact section.
#[derive(Clone, Debug)]
pub struct Contact {
    pub fig6_end: f64,
    pub fig9_end: f64,
    pub plectoneme_end: f64,
    pub collide_end: f64,
    /// Override the grid (the smoke test).
    pub cells: Option<usize>,
}

impl Contact {
    /// Figure 6 to 100 s (it crosses at 68.7 s without contact), Figure 9 to
    /// 200 s (124.1 s), the plectoneme to 100 s (settled by 50 s), collide
    /// to 12 s: about 45 min on 2 cores.
    pub fn full() -> Contact {
        Contact {
            fig6_end: 100.0,
            fig9_end: 200.0,
            plectoneme_end: 100.0,
            collide_end: 12.0,
            cells: None,
        }
    }

    pub fn smoke() -> Contact {
        Contact {
            fig6_end: 0.1,
            fig9_end: 0.1,
            plectoneme_end: 0.1,
            collide_end: 0.1,
            cells: Some(SMOKE_CELLS),
        }
    }
}

/// Sizes of the microscale section (the Stokes limit and thermal
/// fluctuations): every row on the f64 CPU backend.
#[derive(Clone, Debug)]
pub struct Microscale {
    /// `sediment-broadside` in the Stokes limit and at ρ = `settle_density`
    /// to `settle_end` s; `settle_cells` overrides its 32³.
    pub settle_cells: Option<usize>,
    pub settle_end: f64,
    pub settle_density: f64,
    /// The fluctuating fluid without rods: N, Δt (ρ = μ = h = 1), samples
    /// (one a step) and blocks of the error bars.
    pub fluid_cells: usize,
    pub fluid_dt: f64,
    pub fluid_samples: usize,
    pub fluid_blocks: usize,
    /// The Brownian rod: steps of the Stokes-limit and the inertial run,
    /// blocks of the error bars, configurations of the rigid reference and
    /// of the linearised model.
    pub brownian_steps: u64,
    pub inertial_steps: u64,
    /// Steps of the Leimkuhler–Matthews Stokes-limit run of the modes'
    /// equipartition.
    pub lm_steps: u64,
    /// Steps of the Stokes-limit Brownian rod on the GPU backend.
    pub gpu_steps: u64,
    pub brownian_blocks: usize,
    pub configs: usize,
    pub model_configs: usize,
    /// The built-in `flagellum`: its end time (None: the scene's), the grids
    /// of its rigid resistance at its h, and of its straight filament's drag.
    pub flagellum_end: Option<f64>,
    pub flagellum_cells: Vec<usize>,
    pub flagellum_rod_cells: Vec<usize>,
    /// Steps of the same helix held rigidly at every point.
    pub clamp_steps: u64,
    /// The slender helix: grids of its rigid resistance (h = 1), and of the
    /// straight rod's drag for its filament radius.
    pub helix_cells: Vec<usize>,
    pub rod_cells: Vec<usize>,
}

impl Microscale {
    /// What VALIDATION.md is made from: about 15 min on 2 CPU cores.
    pub fn full() -> Microscale {
        Microscale {
            settle_cells: None,
            settle_end: 2.0,
            settle_density: 0.01,
            fluid_cells: 16,
            fluid_dt: 1.0,
            fluid_samples: 20000,
            fluid_blocks: 40,
            brownian_steps: 120_000,
            inertial_steps: 120_000,
            lm_steps: 60_000,
            gpu_steps: 30_000,
            brownian_blocks: 20,
            configs: 64,
            model_configs: 16,
            flagellum_end: None,
            flagellum_cells: vec![32],
            flagellum_rod_cells: vec![32, 64, 128],
            clamp_steps: 1000,
            helix_cells: vec![64, 128],
            rod_cells: vec![32, 64, 128],
        }
    }

    /// Toy sizes (under a minute): checks the pipeline, not the physics.
    pub fn smoke() -> Microscale {
        Microscale {
            settle_cells: Some(SMOKE_CELLS),
            settle_end: 0.02,
            settle_density: 0.01,
            fluid_cells: 8,
            fluid_dt: 1.0,
            fluid_samples: 400,
            fluid_blocks: 10,
            brownian_steps: 1500,
            inertial_steps: 1500,
            lm_steps: 1500,
            gpu_steps: 300,
            brownian_blocks: 5,
            configs: 4,
            model_configs: 2,
            flagellum_end: Some(0.05),
            flagellum_cells: vec![32],
            flagellum_rod_cells: vec![32],
            clamp_steps: 40,
            helix_cells: vec![64],
            rod_cells: vec![32],
        }
    }
}

/// Sizes of the dna-ring section.
#[derive(Clone, Debug)]
pub struct DnaRing {
    /// The 880 bp ring's MC: burn-in sweeps, samples, sweeps between them.
    pub mc_burn: usize,
    pub mc_count: usize,
    pub mc_every: usize,
    /// The 468 bp ring's ΔLk values, points and MC sizes.
    pub pub_dlk: Vec<f64>,
    pub pub_points: usize,
    pub pub_burn: usize,
    pub pub_count: usize,
    pub pub_every: usize,
    /// Dynamics runs: Δt, end time (None: the scene's 1e-4 s) and the
    /// Stokes integrator.
    pub dyn_runs: Vec<(f64, Option<f64>, Integrator)>,
    /// Rows before this time (s) are the buckling, not equilibrium.
    pub skip: f64,
    /// Blocks of the error estimates.
    pub blocks: usize,
    /// Override the grid (the smoke test).
    pub cells: Option<usize>,
}

impl DnaRing {
    /// Measured on 2 cores shared with other work (load average ~8): the
    /// MCs 734 s, the Euler–Maruyama run at 1e-8 s (it stops at its
    /// passage, 7.3e-5 s) 215 s, at 5e-9 s to 1e-4 s 473 s (with the
    /// random-difference drift of before; the step's solve count is the
    /// same now). Rows count from 4e-5 s: at
    /// Δt = 2.5e-9 ⟨Wr⟩ over 1e-5 s windows settles near −1.4 only by then
    /// (−0.28, −0.78, −1.02, −1.24, then −1.43 … −1.33).
    pub fn full() -> DnaRing {
        DnaRing {
            mc_burn: 2000,
            mc_count: 2000,
            mc_every: 10,
            pub_dlk: vec![0.6, 1.0, 1.2, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0, 2.2],
            pub_points: 42,
            pub_burn: 1000,
            pub_count: 2000,
            pub_every: 8,
            dyn_runs: vec![
                (1e-8, None, Integrator::EulerMaruyama),
                (5e-9, None, Integrator::EulerMaruyama),
                (5e-9, None, Integrator::LeimkuhlerMatthews),
                (1e-8, Some(5e-4), Integrator::EulerMaruyama),
            ],
            skip: 4e-5,
            blocks: 10,
            cells: None,
        }
    }

    pub fn smoke() -> DnaRing {
        DnaRing {
            mc_burn: 20,
            mc_count: 20,
            mc_every: 1,
            pub_dlk: vec![1.0, 1.6],
            pub_points: 42,
            pub_burn: 20,
            pub_count: 20,
            pub_every: 1,
            dyn_runs: vec![(1e-8, Some(2e-7), Integrator::LeimkuhlerMatthews)],
            skip: 1e-7,
            blocks: 4,
            cells: Some(SMOKE_CELLS),
        }
    }
}
