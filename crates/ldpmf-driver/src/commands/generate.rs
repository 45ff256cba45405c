//! `ldpmf generate SCENARIO.ron --out DIR`: builds the meso-structure of a scenario (issue #3)
//! and writes it to DIR:
//!
//! | file | content |
//! |---|---|
//! | `scenario.ron` | the scenario as read (fiber-list path resolved) |
//! | `summary.ron` | counts, volumes, timings per stage, content hash |
//! | `nodes.csv` | `node,x,y,z,diameter,kind` (mm; diameter 0 for surface nodes) |
//! | `tetrahedra.csv` | `tet,n0,n1,n2,n3` (positively oriented) |
//! | `cells.csv` | `node,volume,mass,sx,sy,sz,jxx,jyy,jzz,jxy,jyz,jzx` (mm^3, t, t mm, t mm^2) |
//! | `fibers.csv` | `x1,y1,z1,x2,y2,z2` (mm; the fiber-list format, readable as a list) |
//! | `crossings.csv` | `fiber,facet,dx,dy,dz,l_short,l_long` (mm) |
//! | `facets.csv` | with `--facets-csv` only (large): every facet's fields |
//! | `particles.vtu`, `facets.vtu`, `tetrahedra.vtu`, `fibers.vtu` | ParaView files |
//!
//! Numbers are written with the shortest representation that reads back to the same bits.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use ldpmf_geometry::crossing::CrossingsByFacet;
use ldpmf_geometry::fiber::write_fiber_list;
use ldpmf_geometry::mesostructure::{Mesostructure, NodeKind, Summary};
use ldpmf_geometry::specimen::SurfaceKind;
use ldpmf_geometry::vtk;
use serde::Serialize;

use crate::scenario::Scenario;

/// Arguments of `ldpmf generate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario file (RON), e.g. data/scenarios/en14651_sf35.ron.
    pub scenario: PathBuf,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of threads (default: all cores); the result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Replace the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Also write facets.csv (about 25 numbers per facet, 12 facets per tetrahedron).
    #[arg(long)]
    pub facets_csv: bool,
    /// Do not write the VTU files.
    #[arg(long)]
    pub no_vtu: bool,
}

/// What `summary.ron` holds.
#[derive(Debug, Serialize)]
struct SummaryFile<'a> {
    /// FNV-1a hash of the meso-structure (hex), see `Mesostructure::content_hash`.
    content_hash: String,
    /// Number of threads used.
    threads: usize,
    /// The generation summary.
    summary: &'a Summary,
}

fn create(dir: &Path, name: &str) -> Result<BufWriter<File>, String> {
    let path = dir.join(name);
    File::create(&path).map(BufWriter::new).map_err(|e| {
        format!(
            "cannot create {}: {e}; check that the directory is writable",
            path.display()
        )
    })
}

fn io_err(dir: &Path, name: &str) -> impl Fn(std::io::Error) -> String {
    let path = dir.join(name);
    move |e| format!("cannot write {}: {e}", path.display())
}

fn kind_name(kind: NodeKind) -> &'static str {
    match kind {
        NodeKind::Particle => "particle",
        NodeKind::Surface(SurfaceKind::Corner) => "corner",
        NodeKind::Surface(SurfaceKind::Edge) => "edge",
        NodeKind::Surface(SurfaceKind::Face) => "face",
    }
}

/// Writes the CSV tables of `m` into `dir`.
pub fn write_csv(m: &Mesostructure, dir: &Path, facets_csv: bool) -> Result<(), String> {
    let mut w = create(dir, "nodes.csv")?;
    let e = io_err(dir, "nodes.csv");
    writeln!(w, "node,x,y,z,diameter,kind").map_err(&e)?;
    for (k, n) in m.nodes.iter().enumerate() {
        let p = n.position;
        writeln!(
            w,
            "{k},{},{},{},{},{}",
            p.x,
            p.y,
            p.z,
            n.diameter,
            kind_name(n.kind)
        )
        .map_err(&e)?;
    }
    w.flush().map_err(&e)?;

    let mut w = create(dir, "tetrahedra.csv")?;
    let e = io_err(dir, "tetrahedra.csv");
    writeln!(w, "tet,n0,n1,n2,n3").map_err(&e)?;
    for (k, t) in m.tetrahedra.iter().enumerate() {
        writeln!(w, "{k},{},{},{},{}", t[0], t[1], t[2], t[3]).map_err(&e)?;
    }
    w.flush().map_err(&e)?;

    let mut w = create(dir, "cells.csv")?;
    let e = io_err(dir, "cells.csv");
    writeln!(w, "node,volume,mass,sx,sy,sz,jxx,jyy,jzz,jxy,jyz,jzx").map_err(&e)?;
    for (k, (c, n)) in m.cells.iter().zip(&m.masses).enumerate() {
        let (s, j) = (n.static_moment, n.inertia);
        writeln!(
            w,
            "{k},{},{},{},{},{},{},{},{},{},{},{}",
            c.volume,
            n.mass,
            s.x,
            s.y,
            s.z,
            j[(0, 0)],
            j[(1, 1)],
            j[(2, 2)],
            j[(0, 1)],
            j[(1, 2)],
            j[(2, 0)]
        )
        .map_err(&e)?;
    }
    w.flush().map_err(&e)?;

    write_fiber_list(&dir.join("fibers.csv"), &m.fibers).map_err(|e| e.to_string())?;

    let mut w = create(dir, "crossings.csv")?;
    let e = io_err(dir, "crossings.csv");
    writeln!(w, "fiber,facet,dx,dy,dz,l_short,l_long").map_err(&e)?;
    for c in &m.crossings {
        let d = c.direction;
        writeln!(
            w,
            "{},{},{},{},{},{},{}",
            c.fiber, c.facet, d.x, d.y, d.z, c.l_short, c.l_long
        )
        .map_err(&e)?;
    }
    w.flush().map_err(&e)?;

    if facets_csv {
        let mut w = create(dir, "facets.csv")?;
        let e = io_err(dir, "facets.csv");
        writeln!(
            w,
            "facet,tet,i,j,t_x,t_y,t_z,f_x,f_y,f_z,e_x,e_y,e_z,area,projected_area,c_x,c_y,c_z,\
             n_x,n_y,n_z,m_x,m_y,m_z,l_x,l_y,l_z,length,sub_volume"
        )
        .map_err(&e)?;
        for (k, f) in m.facets.iter().enumerate() {
            write!(w, "{k},{},{},{}", f.tet, f.i, f.j).map_err(&e)?;
            for v in &f.vertices {
                write!(w, ",{},{},{}", v.x, v.y, v.z).map_err(&e)?;
            }
            write!(w, ",{},{}", f.area, f.projected_area).map_err(&e)?;
            for v in [f.centroid.coords, f.n, f.m, f.l] {
                write!(w, ",{},{},{}", v.x, v.y, v.z).map_err(&e)?;
            }
            writeln!(w, ",{},{}", f.length, f.sub_volume).map_err(&e)?;
        }
        w.flush().map_err(&e)?;
    }
    Ok(())
}

/// Writes the ParaView files of `m` into `dir`.
pub fn write_vtu(m: &Mesostructure, dir: &Path) -> Result<(), String> {
    let positions = m.positions();
    let diameters = m.diameters();
    let surface: Vec<f64> = m
        .nodes
        .iter()
        .map(|n| f64::from(u8::from(n.is_surface())))
        .collect();
    let volume: Vec<f64> = m.cells.iter().map(|c| c.volume).collect();
    let mass: Vec<f64> = m.masses.iter().map(|c| c.mass).collect();
    vtk::write_particles(
        &dir.join("particles.vtu"),
        &positions,
        &diameters,
        &[
            ("surface", &surface),
            ("cell_volume", &volume),
            ("mass", &mass),
        ],
    )
    .map_err(|e| e.to_string())?;

    let by_facet = CrossingsByFacet::new(m.facets.len(), &m.crossings);
    let crossing_count: Vec<f64> = (0..m.facets.len())
        .map(|k| by_facet.of(k).len() as f64)
        .collect();
    let projected: Vec<f64> = m.facets.iter().map(|f| f.projected_area).collect();
    let tet: Vec<f64> = m.facets.iter().map(|f| f.tet as f64).collect();
    let normal: Vec<f64> = m
        .facets
        .iter()
        .flat_map(|f| [f.n.x, f.n.y, f.n.z])
        .collect();
    vtk::write_facets(
        &dir.join("facets.vtu"),
        &m.facets,
        &[
            ("projected_area", &projected),
            ("tet", &tet),
            ("n", &normal),
            ("fiber_crossings", &crossing_count),
        ],
    )
    .map_err(|e| e.to_string())?;

    vtk::write_tetrahedra(
        &dir.join("tetrahedra.vtu"),
        &positions,
        &m.tetrahedra,
        &[("diameter", &diameters), ("surface", &surface)],
        &[],
    )
    .map_err(|e| e.to_string())?;

    let mut per_fiber = vec![0.0; m.fibers.len()];
    for c in &m.crossings {
        per_fiber[c.fiber] += 1.0;
    }
    let length: Vec<f64> = m.fibers.iter().map(|f| f.length).collect();
    vtk::write_fibers(
        &dir.join("fibers.vtu"),
        &m.fibers,
        &[("length", &length), ("crossings", &per_fiber)],
    )
    .map_err(|e| e.to_string())?;
    Ok(())
}

/// Runs `ldpmf generate`.
pub fn run(args: Args) -> crate::CliResult {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    std::fs::create_dir_all(&args.out).map_err(|e| {
        format!(
            "cannot create the output directory {}: {e}",
            args.out.display()
        )
    })?;
    let spec = scenario.mesostructure_spec();
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    let m = Mesostructure::generate_in_pool(&spec, threads)
        .map_err(|e| format!("scenario file {}: {e}", args.scenario.display()))?;

    // A fiber-list path is absolute here (`Scenario::from_file`), so the copy can be re-read
    // from `args.out` and regenerates the same content hash.
    let text = scenario.to_ron_string().map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("scenario.ron"), text)
        .map_err(io_err(&args.out, "scenario.ron"))?;
    let hash = format!("{:016x}", m.content_hash());
    let summary = SummaryFile {
        content_hash: hash.clone(),
        threads,
        summary: &m.summary,
    };
    let text = ron::ser::to_string_pretty(&summary, ron::ser::PrettyConfig::default())
        .map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("summary.ron"), text).map_err(io_err(&args.out, "summary.ron"))?;
    write_csv(&m, &args.out, args.facets_csv)?;
    if !args.no_vtu {
        write_vtu(&m, &args.out)?;
    }

    let s = &m.summary;
    println!("{}", s.specimen);
    println!(
        "  {} particles, {} surface nodes, {} tetrahedra ({} outside removed, {} slivers), {} facets",
        s.particles, s.surface_nodes, s.tetrahedra, s.removed_outside, s.removed_slivers, s.facets
    );
    println!(
        "  aggregate {:.1} of {:.1} cm^3 placed (v_a0 = {:.4}); cell volume {:.6e} of {:.6e} mm^3",
        s.placed_aggregate_volume_mm3 / 1e3,
        s.target_aggregate_volume_mm3 / 1e3,
        s.simulated_aggregate_fraction,
        s.cell_volume_mm3,
        s.lattice_volume_mm3
    );
    println!("  {} fibers, {} crossings", s.fibers, s.crossings);
    println!(
        "  {:.3} s on {threads} thread(s); content hash {hash}; written to {}",
        s.times.total,
        args.out.display()
    );
    Ok(())
}
