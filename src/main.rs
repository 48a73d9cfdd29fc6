//! The `coarsefoam` command line: thin; every subcommand calls the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use coarsefoam::foam::{self, write};
use coarsefoam::mesh;

/// A spinner on a terminal, nothing in a pipe (indicatif hides itself when stderr is not a tty).
fn progress(msg: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_message(msg.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(120));
    pb
}

#[derive(Parser)]
#[command(
    name = "coarsefoam",
    version,
    about = "OpenFOAM-case-driven CoarseMP-PIC solver"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse an OpenFOAM file and write it back (expanded) to standard output: a debugging aid.
    Parse {
        /// The file (`.gz` read transparently).
        file: PathBuf,
        /// Write binary lists.
        #[arg(long)]
        binary: bool,
        /// Significant digits (0: shortest exact).
        #[arg(long, default_value_t = 0)]
        precision: usize,
    },
    /// Generate `constant/polyMesh` from `system/blockMeshDict` (as OpenFOAM's blockMesh).
    Mesh {
        /// The case directory.
        case: PathBuf,
        /// Write binary mesh files (default: the controlDict's writeFormat).
        #[arg(long)]
        binary: bool,
    },
    /// Check the mesh of a case and print a checkMesh-like report; non-zero exit if a check fails.
    Check {
        /// The case directory.
        case: PathBuf,
    },
    /// Run a case (MPPICFoam's case layout and keywords): scene decision, injection, parcel motion,
    /// time directories.
    Run {
        /// The case directory.
        case: PathBuf,
        /// Reproduce an OpenFOAM version step for step instead of the accurate default integration.
        #[arg(long, value_parser = ["v1912"])]
        compat: Option<String>,
        /// The cloud's name.
        #[arg(long, default_value = "kinematicCloud")]
        cloud: String,
        /// Print only errors (the same as `--log-level quiet`).
        #[arg(long)]
        quiet: bool,
        /// What the log holds: `full` (OpenFOAM's and MPPICFoam's log, with the cloud's summary
        /// every step), `brief` (the time and solver lines, without the per-step cloud summary),
        /// `quiet` (errors only).
        #[arg(long, value_parser = ["full", "brief", "quiet"], default_value = "full")]
        log_level: String,
        /// Seed of the cloud's random stream (injection, stochastic isotropy); 0 is v1912's serial
        /// stream, other values give independent samples.
        #[arg(long, default_value_t = 0)]
        seed: u32,
    },
    /// Everything a newcomer needs in one command: write a shipped case (the thrown bead by default)
    /// into a fresh directory, mesh it, run it and export it for ParaView; then say where the output
    /// is and how to open it. Nothing in the repository's `foam-cases/` is touched.
    Demo {
        /// The shipped case: thrown-bead or settling-bead.
        #[arg(long, default_value = "thrown-bead")]
        case: String,
        /// Where to write it (default: `coarsefoam-demo/<case>` in the current directory); it must be
        /// absent or empty.
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Print only errors and the closing summary.
        #[arg(long)]
        quiet: bool,
    },
    /// Compare two cases at the given times: fields (`--fields`, relative to the field's largest value)
    /// and the parcels (matched by origId) where the first case has a cloud; with `--logs`, also the
    /// cloud summaries the two runs logged at every step (parcels, mass, momentum, fates).
    Compare {
        /// The first case (the reference, e.g. MPPICFoam's run).
        a: PathBuf,
        /// The second case.
        b: PathBuf,
        /// Time directory names to compare.
        #[arg(long, num_args = 1.., required_unless_present = "logs")]
        times: Vec<String>,
        /// The two runs' logs (first case's, second case's), compared step by step.
        #[arg(long, num_args = 2, value_names = ["LOG_A", "LOG_B"])]
        logs: Vec<PathBuf>,
        /// The cloud.
        #[arg(long, default_value = "kinematicCloud")]
        cloud: String,
        /// Fields to compare (file names in the time directories, e.g. `U p phi`).
        #[arg(long, num_args = 1..)]
        fields: Vec<String>,
        /// Fail (non-zero exit) if a relative difference exceeds this.
        #[arg(long)]
        tol: Option<f64>,
    },
    /// The riser report of a run: in-situ and delivered concentration, solids velocity and slip per
    /// size class, pressure gradient, wall shear and the mixture momentum balance (Markdown on
    /// standard output; `--csv` writes one row per time and class for plotting).
    RiserReport {
        /// The case directory.
        case: PathBuf,
        /// The first time included (s): the time means start there.
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Size-class edges (mm), comma-separated, increasing.
        #[arg(long, default_value = "1,3,8,13,18,24,30", value_delimiter = ',')]
        classes: Vec<f64>,
        /// Axial sections of the concentration profile.
        #[arg(long, default_value_t = 10)]
        sections: usize,
        /// The cloud's name.
        #[arg(long, default_value = "kinematicCloud")]
        cloud: String,
        /// Also write the per-time, per-class figures to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// The run's log: -dp/dz from the driving gradient of every time step (the written times
        /// alone sample a gradient that fluctuates from step to step).
        #[arg(long)]
        log: Option<PathBuf>,
    },
    /// Export the mesh and the cell fields of every time directory to VTK (`VTK/*.vtu`, `.vtp`, `.pvd`).
    Vtk {
        /// The case directory.
        case: PathBuf,
        /// Only the latest time.
        #[arg(long)]
        latest: bool,
        /// Skip the boundary patches.
        #[arg(long)]
        no_patches: bool,
        /// Skip the Lagrangian clouds.
        #[arg(long)]
        no_clouds: bool,
    },
    /// Layer-averaged profile of a cell field along an axis (volume-weighted over slabs: one per cell
    /// layer of a layered mesh, else `--bins` equal slabs), for one case or two side by side with
    /// their L1 difference; for `alpha.*` fields also the bed height.
    Profile {
        /// The case.
        a: PathBuf,
        /// A second case on the same mesh, compared with the first.
        b: Option<PathBuf>,
        /// The time directory.
        #[arg(long)]
        time: String,
        /// The scalar field (e.g. `alpha.air`, `p`).
        #[arg(long)]
        field: String,
        /// The axis along which the profile runs.
        #[arg(long, default_value = "z", value_parser = ["x", "y", "z"])]
        axis: String,
        /// Equal slabs instead of one per cell layer.
        #[arg(long)]
        bins: Option<usize>,
    },
}

/// `coarsefoam mesh`: blockMesh from `system/blockMeshDict` into `constant/polyMesh`.
fn mesh_case(case: &std::path::Path, binary: bool) -> Result<(), Box<dyn std::error::Error>> {
    let pb = progress("blockMesh: generating");
    let m = mesh::blockmesh::block_mesh_case(case)?;
    pb.set_message("blockMesh: writing constant/polyMesh");
    // As blockMesh: the case's writeFormat, writePrecision and writeCompression.
    let mut opts = if case.join("system/controlDict").exists() {
        coarsefoam::case::Control::read(case)?.write_options()
    } else {
        write::WriteOptions::default()
    };
    if binary {
        opts.format = write::Format::Binary;
    }
    // blockMesh writes points with at least 10 significant digits.
    opts.precision = opts.precision.max(10);
    mesh::write_polymesh(&case.join("constant/polyMesh"), &m, &opts)?;
    pb.finish_and_clear();
    println!(
        "Wrote {}: {} points, {} faces ({} internal), {} cells, {} patches",
        case.join("constant/polyMesh").display(),
        m.n_points(),
        m.n_faces(),
        m.n_internal_faces(),
        m.n_cells(),
        m.patches.len()
    );
    Ok(())
}

/// `coarsefoam vtk`: the case's time directories (and clouds) as VTK files; returns the files.
fn export_vtk(
    case: &std::path::Path,
    opts: &coarsefoam::vtk::ExportOptions,
) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    let pb = progress("VTK export");
    let files = coarsefoam::vtk::export_case(case, opts)?;
    pb.finish_and_clear();
    Ok(files)
}

/// The options of `coarsefoam run` (the default integration unless `compat` names a version).
fn run_options(
    compat: Option<&str>,
    cloud: String,
    log_level: &str,
    seed: u32,
) -> coarsefoam::run::RunOptions {
    coarsefoam::run::RunOptions {
        mode: if compat.is_some() {
            coarsefoam::cloud::motion::Mode::V1912
        } else {
            coarsefoam::cloud::motion::Mode::Accurate
        },
        cloud: Some(cloud),
        quiet: log_level == "quiet",
        brief: log_level == "brief",
        progress: true,
        seed,
        ..Default::default()
    }
}

/// `coarsefoam demo`: write, mesh, run and export a shipped case, then say how to open it.
fn demo(case: &str, dir: Option<PathBuf>, quiet: bool) -> Result<(), Box<dyn std::error::Error>> {
    let shipped = coarsefoam::demo::find(case)?;
    let dir = dir.unwrap_or_else(|| coarsefoam::demo::default_dir(shipped));
    coarsefoam::demo::write_case(shipped, &dir)?;
    if !quiet {
        println!("Wrote the {} case into {}", shipped.name, dir.display());
    }
    mesh_case(&dir, false)?;
    let level = if quiet { "quiet" } else { "full" };
    coarsefoam::run::run(&dir, &run_options(None, "kinematicCloud".into(), level, 0))?;
    let files = export_vtk(&dir, &coarsefoam::vtk::ExportOptions::default())?;
    let pvd = files
        .iter()
        .find(|f| f.extension().is_some_and(|e| e == "pvd"))
        .map(PathBuf::as_path);
    print!("{}", coarsefoam::demo::how_to_open(shipped, &dir, pvd));
    Ok(())
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
        Command::Parse {
            file,
            binary,
            precision,
        } => {
            let f = foam::read_file(&file)?;
            let opts = write::WriteOptions {
                format: if binary {
                    write::Format::Binary
                } else {
                    write::Format::Ascii
                },
                precision,
                compress: false,
            };
            use std::io::Write;
            std::io::stdout().write_all(&write::to_bytes(&f, &opts))?;
        }
        Command::Mesh { case, binary } => mesh_case(&case, binary)?,
        Command::Check { case } => {
            let pb = progress("checkMesh: reading");
            let m = mesh::read_polymesh(&case.join("constant/polyMesh"))?;
            pb.set_message("checkMesh: geometry");
            let g = mesh::Geometry::new(&m);
            let report = mesh::check(&m, &g);
            pb.finish_and_clear();
            print!("{report}");
            if !report.ok() {
                return Err("mesh checks failed".into());
            }
        }
        Command::Run {
            case,
            compat,
            cloud,
            quiet,
            log_level,
            seed,
        } => {
            let log_level = if quiet { "quiet" } else { log_level.as_str() };
            // Until parallel runs exist, a decomposed case is refused rather than run serially.
            coarsefoam::case::refuse_decomposed(&case)?;
            let opts = run_options(compat.as_deref(), cloud, log_level, seed);
            coarsefoam::run::run(&case, &opts)?;
        }
        Command::Demo { case, dir, quiet } => demo(&case, dir, quiet)?,
        Command::Compare {
            a,
            b,
            times,
            cloud,
            fields,
            tol,
            logs,
        } => {
            let mut worst: f64 = 0.0;
            if let [la, lb] = logs.as_slice() {
                let read = |p: &PathBuf| {
                    std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))
                };
                let d = coarsefoam::compare::compare_logs(&read(la)?, &read(lb)?, &cloud);
                println!(
                    "cloud summaries: {} steps in {}, {} in {}",
                    d.steps_a,
                    la.display(),
                    d.steps_b,
                    lb.display()
                );
                println!(
                    "{:<58} {:>6} {:>6} {:>12} {:>10}",
                    "line", "steps", "equal", "max rel diff", "first diff"
                );
                for l in &d.lines {
                    println!(
                        "{:<58} {:>6} {:>6} {:>12.3e} {:>10}",
                        l.label,
                        l.lines,
                        l.equal,
                        l.max_rel,
                        l.first_diff.map_or("-".to_string(), |s| s.to_string())
                    );
                }
                for (step, line) in d.unmatched.iter().take(10) {
                    println!("step {step}: only in one log: {}", line.trim());
                }
                worst = worst.max(d.worst());
            }

            if !fields.is_empty() {
                println!(
                    "{:<12} {:<10} {:>9} {:>12} {:>14} {:>14}",
                    "time", "field", "values", "max|a|", "max|da|/max|a|", "patches"
                );
                for t in &times {
                    for f in &fields {
                        let d = coarsefoam::compare::compare_field(&a, &b, t, f)?;
                        println!(
                            "{:<12} {:<10} {:>9} {:>12.4e} {:>14.3e} {:>14.3e}",
                            d.time,
                            d.name,
                            d.n_values,
                            d.scale,
                            d.max_internal_rel,
                            d.max_boundary_rel
                        );
                        worst = worst.max(d.max_internal_rel).max(d.max_boundary_rel);
                    }
                }
            }
            let clouds = times
                .iter()
                .filter(|t| a.join(t.as_str()).join("lagrangian").join(&cloud).is_dir())
                .collect::<Vec<_>>();
            if (fields.is_empty() && !times.is_empty()) || !clouds.is_empty() {
                println!(
                    "{:<12} {:>8} {:>8} {:>8} {:>12} {:>12}",
                    "time", "parcelsA", "parcelsB", "matched", "max|dx|/L", "max|dU|/Umax"
                );
                let times = if fields.is_empty() {
                    times.iter().collect()
                } else {
                    clouds
                };
                for t in times {
                    let d = coarsefoam::compare::compare_cloud(&a, &b, &cloud, t)?;
                    println!(
                        "{:<12} {:>8} {:>8} {:>8} {:>12.3e} {:>12.3e}",
                        d.time, d.n_a, d.n_b, d.matched, d.max_dx_rel, d.max_du_rel
                    );
                    worst = worst.max(d.max_dx_rel).max(d.max_du_rel);
                    if d.matched != d.n_a || d.n_a != d.n_b {
                        worst = f64::INFINITY;
                    }
                }
            }
            if let Some(tol) = tol
                && worst > tol
            {
                return Err(format!("differences above {tol:e}").into());
            }
        }
        Command::Profile {
            a,
            b,
            time,
            field,
            axis,
            bins,
        } => {
            let axis = match axis.as_str() {
                "x" => 0,
                "y" => 1,
                _ => 2,
            };
            let pa = coarsefoam::post::profile(&a, &time, &field, axis, bins)?;
            let pb = match &b {
                Some(b) => Some(coarsefoam::post::profile(b, &time, &field, axis, bins)?),
                None => None,
            };
            println!("# {field} at {time}, {} slabs", pa.values.len());
            for (k, c) in pa.centres().iter().enumerate() {
                match &pb {
                    Some(pb) => {
                        println!("{c:<14.6e} {:<14.6e} {:<14.6e}", pa.values[k], pb.values[k])
                    }
                    None => println!("{c:<14.6e} {:<14.6e}", pa.values[k]),
                }
            }
            let ends = |p: &coarsefoam::post::Profile| {
                p.values.first().copied().unwrap_or(f64::NAN)
                    - p.values.last().copied().unwrap_or(f64::NAN)
            };
            println!("# first - last slab: {:.6e}", ends(&pa));
            if let Some(pb) = &pb {
                println!("# first - last slab (b): {:.6e}", ends(pb));
                println!(
                    "# L1 difference: {:.4e}",
                    coarsefoam::post::l1_relative(&pa, pb)?
                );
            }
            if field.starts_with("alpha.") {
                let h = |p: &coarsefoam::post::Profile| {
                    coarsefoam::post::bed_height(p)
                        .map_or("none".to_string(), |h| format!("{h:.6e}"))
                };
                println!("# bed height: {}", h(&pa));
                if let Some(pb) = &pb {
                    println!("# bed height (b): {}", h(pb));
                }
            }
        }
        Command::RiserReport {
            case,
            from,
            classes,
            sections,
            cloud,
            csv,
            log,
        } => {
            let opts = coarsefoam::post::riser::RiserOptions {
                from,
                edges: classes.iter().map(|d| d * 1e-3).collect(),
                cloud,
                sections,
                log,
            };
            let report = coarsefoam::post::riser::riser_report(&case, &opts)?;
            print!("{}", report.markdown());
            if let Some(path) = csv {
                std::fs::write(&path, report.csv()).map_err(|e| {
                    coarsefoam::foam::FoamError::file(&path, format!("cannot write: {e}"))
                })?;
                println!("\nWrote {}", path.display());
            }
        }
        Command::Vtk {
            case,
            latest,
            no_patches,
            no_clouds,
        } => {
            let opts = coarsefoam::vtk::ExportOptions {
                latest_only: latest,
                patches: !no_patches,
                clouds: !no_clouds,
                ..Default::default()
            };
            for f in &export_vtk(&case, &opts)? {
                println!("Wrote {}", f.display());
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("coarsefoam: error: {e}");
            ExitCode::FAILURE
        }
    }
}
