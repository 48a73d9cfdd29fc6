//! Parcel storage as a structure of arrays, and the `lagrangian/<cloud>/` files as v1912 writes them.

use std::path::Path;

use nalgebra::Vector3;

use crate::case::TimeDir;
use crate::foam::write::{Format, WriteOptions, write_file};
use crate::foam::{self, FoamError, FoamFile, FoamResult, Item, List};

/// The parcels of a cloud, one entry per parcel in every array (cloud order: injected parcels are
/// appended).
#[derive(Clone, Debug, Default)]
pub struct Parcels {
    /// Position (m).
    pub x: Vec<Vector3<f64>>,
    /// Barycentric coordinates in the parcel's tet.
    pub coords: Vec<[f64; 4]>,
    /// Cell.
    pub cell: Vec<usize>,
    /// Face of the cell that carries the tet.
    pub tet_face: Vec<usize>,
    /// Triangle of that face's fan.
    pub tet_pt: Vec<usize>,
    /// Velocity (m/s).
    pub u: Vec<Vector3<f64>>,
    /// Diameter (m).
    pub d: Vec<f64>,
    /// Target diameter (m).
    pub d_target: Vec<f64>,
    /// Density (kg/m^3).
    pub rho: Vec<f64>,
    /// Particles per parcel.
    pub n_particle: Vec<f64>,
    /// Age (s).
    pub age: Vec<f64>,
    /// Turbulent time scale (s).
    pub t_turb: Vec<f64>,
    /// Turbulent dispersion velocity (m/s).
    pub u_turb: Vec<Vector3<f64>>,
    /// Last MPPIC correction velocity (m/s).
    pub u_correct: Vec<Vector3<f64>>,
    /// Active (a stuck parcel is inactive).
    pub active: Vec<bool>,
    /// Injector id (`typeId`).
    pub type_id: Vec<i64>,
    /// Original id, unique per processor.
    pub orig_id: Vec<i64>,
    /// Original processor.
    pub orig_proc: Vec<i64>,
    /// Parcels ever created on this processor, the next `origId` (v1912's `particleCount`, kept in
    /// `uniform/lagrangian/<cloud>/cloudProperties`); at least the largest `origId` plus one.
    pub particle_count: i64,
}

/// Cloud totals, as MPPICFoam's cloud info reports them.
#[derive(Clone, Copy, Debug, Default)]
pub struct CloudTotals {
    /// Number of parcels.
    pub parcels: usize,
    /// Mass in the system (kg).
    pub mass: f64,
    /// Linear momentum (kg m/s).
    pub momentum: Vector3<f64>,
    /// Linear kinetic energy (J).
    pub kinetic_energy: f64,
    /// Average particles per parcel.
    pub particles_per_parcel: f64,
}

impl std::fmt::Display for CloudTotals {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "    Current number of parcels       = {}", self.parcels)?;
        writeln!(f, "    Current mass in system          = {}", self.mass)?;
        writeln!(
            f,
            "    Linear momentum                 = ({} {} {})",
            self.momentum.x, self.momentum.y, self.momentum.z
        )?;
        writeln!(
            f,
            "   |Linear momentum|                = {}",
            self.momentum.norm()
        )?;
        writeln!(
            f,
            "    Linear kinetic energy           = {}",
            self.kinetic_energy
        )?;
        write!(
            f,
            "    Average particle per parcel     = {}",
            self.particles_per_parcel
        )
    }
}

/// Scratch space of [`Parcels::sort_by_cell`], reused across steps.
#[derive(Default)]
pub struct SortScratch {
    start: Vec<usize>,
    perm: Vec<usize>,
    dest: Parcels,
}

/// One parcel's values, for pushing.
#[derive(Clone, Debug)]
pub struct Parcel {
    /// Position (m).
    pub x: Vector3<f64>,
    /// Barycentric coordinates.
    pub coords: [f64; 4],
    /// Cell.
    pub cell: usize,
    /// Tet face.
    pub tet_face: usize,
    /// Tet point.
    pub tet_pt: usize,
    /// Velocity (m/s).
    pub u: Vector3<f64>,
    /// Diameter (m).
    pub d: f64,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Particles per parcel.
    pub n_particle: f64,
    /// Type id.
    pub type_id: i64,
    /// Original id.
    pub orig_id: i64,
}

impl Parcel {
    /// A test parcel of 1 mm and 2500 kg/m^3 at (0.5, 0.5, 0.5) (tet coordinates 1/4 each) in
    /// `cell`, with velocity `u` (m/s) and `origId` `orig_id`.
    #[cfg(test)]
    pub(crate) fn test_at(cell: usize, u: nalgebra::Vector3<f64>, orig_id: i64) -> Parcel {
        Parcel {
            x: nalgebra::Vector3::new(0.5, 0.5, 0.5),
            coords: [0.25; 4],
            cell,
            tet_face: 0,
            tet_pt: 1,
            u,
            d: 1e-3,
            rho: 2500.0,
            n_particle: 1.0,
            type_id: -1,
            orig_id,
        }
    }
}

impl Parcels {
    /// Number of parcels.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True if there is no parcel.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a parcel (age 0, active, no turbulence or correction).
    pub fn push(&mut self, p: Parcel) {
        self.x.push(p.x);
        self.coords.push(p.coords);
        self.cell.push(p.cell);
        self.tet_face.push(p.tet_face);
        self.tet_pt.push(p.tet_pt);
        self.u.push(p.u);
        self.d.push(p.d);
        self.d_target.push(0.0);
        self.rho.push(p.rho);
        self.n_particle.push(p.n_particle);
        self.age.push(0.0);
        self.t_turb.push(0.0);
        self.u_turb.push(Vector3::zeros());
        self.u_correct.push(Vector3::zeros());
        self.active.push(true);
        self.type_id.push(p.type_id);
        self.orig_id.push(p.orig_id);
        self.orig_proc.push(0);
    }

    /// Keeps the parcels for which `keep` is true, preserving order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn filter<T: Clone>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        filter(&mut self.x, keep);
        filter(&mut self.coords, keep);
        filter(&mut self.cell, keep);
        filter(&mut self.tet_face, keep);
        filter(&mut self.tet_pt, keep);
        filter(&mut self.u, keep);
        filter(&mut self.d, keep);
        filter(&mut self.d_target, keep);
        filter(&mut self.rho, keep);
        filter(&mut self.n_particle, keep);
        filter(&mut self.age, keep);
        filter(&mut self.t_turb, keep);
        filter(&mut self.u_turb, keep);
        filter(&mut self.u_correct, keep);
        filter(&mut self.active, keep);
        filter(&mut self.type_id, keep);
        filter(&mut self.orig_id, keep);
        filter(&mut self.orig_proc, keep);
    }

    /// Reorders the parcels by cell, stably (parcels of one cell keep their order), so that each
    /// cell's parcels are contiguous and a per-cell sum is a deterministic gather. A counting sort,
    /// O(parcels + cells); does nothing when the parcels are already in cell order. Returns true if
    /// it reordered.
    pub fn sort_by_cell(&mut self, n_cells: usize, s: &mut SortScratch) -> bool {
        if self.cell.windows(2).all(|w| w[0] <= w[1]) {
            return false;
        }
        let n_cells = n_cells.max(self.cell.iter().copied().max().map_or(0, |m| m + 1));
        s.start.clear();
        s.start.resize(n_cells + 1, 0);
        for &c in &self.cell {
            s.start[c + 1] += 1;
        }
        for k in 0..n_cells {
            s.start[k + 1] += s.start[k];
        }
        s.perm.clear();
        s.perm.resize(self.len(), 0);
        for (i, &c) in self.cell.iter().enumerate() {
            s.perm[s.start[c]] = i;
            s.start[c] += 1;
        }
        // Gather every array into the scratch copy, the arrays in parallel, then swap.
        let perm = &s.perm;
        let d = &mut s.dest;
        fn gather<T: Copy + Send + Sync>(src: &[T], perm: &[usize], dst: &mut Vec<T>) {
            dst.clear();
            dst.extend(perm.iter().map(|&i| src[i]));
        }
        rayon::scope(|sc| {
            sc.spawn(|_| gather(&self.x, perm, &mut d.x));
            sc.spawn(|_| gather(&self.u, perm, &mut d.u));
            sc.spawn(|_| gather(&self.u_turb, perm, &mut d.u_turb));
            sc.spawn(|_| gather(&self.u_correct, perm, &mut d.u_correct));
            sc.spawn(|_| gather(&self.coords, perm, &mut d.coords));
            sc.spawn(|_| gather(&self.cell, perm, &mut d.cell));
            sc.spawn(|_| gather(&self.tet_face, perm, &mut d.tet_face));
            sc.spawn(|_| gather(&self.tet_pt, perm, &mut d.tet_pt));
            sc.spawn(|_| gather(&self.d, perm, &mut d.d));
            sc.spawn(|_| gather(&self.d_target, perm, &mut d.d_target));
            sc.spawn(|_| gather(&self.rho, perm, &mut d.rho));
            sc.spawn(|_| gather(&self.n_particle, perm, &mut d.n_particle));
            sc.spawn(|_| gather(&self.age, perm, &mut d.age));
            sc.spawn(|_| gather(&self.t_turb, perm, &mut d.t_turb));
            sc.spawn(|_| gather(&self.active, perm, &mut d.active));
            sc.spawn(|_| gather(&self.type_id, perm, &mut d.type_id));
            sc.spawn(|_| gather(&self.orig_id, perm, &mut d.orig_id));
            sc.spawn(|_| gather(&self.orig_proc, perm, &mut d.orig_proc));
        });
        d.particle_count = self.particle_count;
        std::mem::swap(self, d);
        true
    }

    /// Mass of parcel `i` (kg): nParticle rho pi d^3 / 6.
    pub fn parcel_mass(&self, i: usize) -> f64 {
        // v1912's order of operations: nParticle*(rho*(pi/6*d^3)).
        let d = self.d[i];
        self.n_particle[i] * (self.rho[i] * (std::f64::consts::PI / 6.0 * (d * d * d)))
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f64 {
        (0..self.len()).map(|i| self.parcel_mass(i)).sum()
    }

    /// The totals MPPICFoam prints for a cloud: parcels, mass (kg), linear momentum (kg m/s), its
    /// magnitude, kinetic energy (J), average particles per parcel; summed in storage order.
    pub fn totals(&self) -> CloudTotals {
        self.totals_in(0..self.len())
    }

    /// [`Parcels::totals`] summed over the parcels in the order `order` gives.
    pub fn totals_in(&self, order: impl Iterator<Item = usize>) -> CloudTotals {
        let mut t = CloudTotals {
            parcels: self.len(),
            ..Default::default()
        };
        let mut particles = 0.0;
        for i in order {
            let m = self.parcel_mass(i);
            t.mass += m;
            t.momentum += m * self.u[i];
            t.kinetic_energy += 0.5 * m * self.u[i].norm_squared();
            particles += self.n_particle[i];
        }
        t.particles_per_parcel = if self.is_empty() {
            0.0
        } else {
            particles / self.len() as f64
        };
        t
    }

    /// Writes `lagrangian/<cloud>/` and `uniform/lagrangian/<cloud>/cloudProperties` into a time
    /// directory being written, as v1912 does (`positions` in the v1706 format, `coordinates`
    /// barycentric, one file per field).
    pub fn write(
        &self,
        td: &TimeDir,
        cloud: &str,
        time_name: &str,
        opts: &WriteOptions,
    ) -> FoamResult<()> {
        let n = self.len();
        let loc = format!("{time_name}/lagrangian/{cloud}");
        let dir = format!("lagrangian/{cloud}");
        let ascii = opts.format == Format::Ascii;
        let put = |object: &str, class: &str, list: List| -> FoamResult<()> {
            let mut f = FoamFile::new(class, object, Some(&loc));
            f.items.push(Item::List(list));
            write_file(&td.path(&format!("{dir}/{object}"))?, &f, opts).map(|_| ())
        };
        // Parcel records.
        let mut pos = Vec::with_capacity(2 * n);
        let mut coo = Vec::with_capacity(4 * n);
        for i in 0..n {
            pos.push(Item::List(List::Scalars(vec![
                self.x[i].x,
                self.x[i].y,
                self.x[i].z,
            ])));
            pos.push(Item::Label(self.cell[i] as i64));
            coo.push(Item::List(List::Scalars(self.coords[i].to_vec())));
            coo.push(Item::Label(self.cell[i] as i64));
            coo.push(Item::Label(self.tet_face[i] as i64));
            coo.push(Item::Label(self.tet_pt[i] as i64));
        }
        let cloud_class = "Cloud<basicKinematicMPPICParcel>";
        put("positions", cloud_class, List::Items(pos))?;
        put("coordinates", cloud_class, List::Items(coo))?;
        let vectors = |v: &[Vector3<f64>]| -> List {
            compact(
                ascii,
                List::Tuples {
                    width: 3,
                    data: v.iter().flat_map(|u| [u.x, u.y, u.z]).collect(),
                },
            )
        };
        let scalars = |v: &[f64]| compact(ascii, List::Scalars(v.to_vec()));
        let labels = |v: &[i64]| compact(ascii, List::Labels(v.to_vec()));
        put("U", "vectorField", vectors(&self.u))?;
        put("UCorrect", "vectorField", vectors(&self.u_correct))?;
        put("UTurb", "vectorField", vectors(&self.u_turb))?;
        put("d", "scalarField", scalars(&self.d))?;
        put("dTarget", "scalarField", scalars(&self.d_target))?;
        put("nParticle", "scalarField", scalars(&self.n_particle))?;
        put("rho", "scalarField", scalars(&self.rho))?;
        put("age", "scalarField", scalars(&self.age))?;
        put("tTurb", "scalarField", scalars(&self.t_turb))?;
        let act: Vec<i64> = self.active.iter().map(|&a| i64::from(a)).collect();
        put("active", "labelField", labels(&act))?;
        put("typeId", "labelField", labels(&self.type_id))?;
        put("origId", "labelField", labels(&self.orig_id))?;
        put("origProcId", "labelField", labels(&self.orig_proc))?;
        // uniform/lagrangian/<cloud>/cloudProperties
        let text = format!(
            "geometry coordinates;\nprocessor0 {{ particleCount {}; }}\n",
            self.orig_id
                .iter()
                .copied()
                .max()
                .map_or(0, |m| m + 1)
                .max(self.particle_count)
        );
        let mut f = FoamFile::new(
            "dictionary",
            "cloudProperties",
            Some(&format!("{time_name}/uniform/lagrangian/{cloud}")),
        );
        f.body = foam::parse_str(&text, None)?.body;
        let opts_ascii = WriteOptions {
            format: Format::Ascii,
            ..*opts
        };
        write_file(
            &td.path(&format!("uniform/lagrangian/{cloud}/cloudProperties"))?,
            &f,
            &opts_ascii,
        )?;
        Ok(())
    }

    /// Reads the parcels of `time_dir/lagrangian/<cloud>/` (from `coordinates`; `x` is left for the
    /// caller to compute from the mesh, or taken from `positions` when present).
    pub fn read(time_dir: &Path, cloud: &str) -> FoamResult<Parcels> {
        let dir = time_dir.join("lagrangian").join(cloud);
        if !dir.join("coordinates").exists() && !dir.join("coordinates.gz").exists() {
            return Ok(Parcels {
                particle_count: particle_count(time_dir, cloud)?,
                ..Default::default()
            });
        }
        let coords_file = foam::read_file(&dir.join("coordinates"))?;
        let recs = first_list(&coords_file, &dir.join("coordinates"))?.items();
        let bad = |what: &str| {
            FoamError::file(
                &dir.join("coordinates"),
                format!("bad parcel record: {what}"),
            )
        };
        let mut p = Parcels::default();
        for r in recs.chunks(4) {
            let [Item::List(c), cell, tf, tp] = r else {
                return Err(bad("expected (a b c d) celli tetFacei tetPti"));
            };
            let c = c
                .to_scalars()
                .filter(|v| v.len() == 4)
                .ok_or_else(|| bad("4 coordinates"))?;
            let label = |i: &Item| {
                i.as_i64()
                    .and_then(|v| usize::try_from(v).ok())
                    .ok_or_else(|| bad("labels"))
            };
            p.coords.push([c[0], c[1], c[2], c[3]]);
            p.cell.push(label(cell)?);
            p.tet_face.push(label(tf)?);
            p.tet_pt.push(label(tp)?);
        }
        let n = p.coords.len();
        let field = |name: &str| -> FoamResult<Option<List>> {
            let path = dir.join(name);
            if !path.exists()
                && !path.with_extension("gz").exists()
                && !dir.join(format!("{name}.gz")).exists()
            {
                return Ok(None);
            }
            let f = foam::read_file(&path)?;
            let l = first_list(&f, &path)?.clone();
            if l.len() != n {
                return Err(FoamError::file(
                    &path,
                    format!("has {} values for {n} parcels", l.len()),
                ));
            }
            Ok(Some(l))
        };
        let vec3 = |name: &str| -> FoamResult<Vec<Vector3<f64>>> {
            Ok(match field(name)? {
                Some(l) => l
                    .to_tuples(3)
                    .ok_or_else(|| FoamError::file(&dir.join(name), "expected vectors"))?
                    .chunks_exact(3)
                    .map(|c| Vector3::new(c[0], c[1], c[2]))
                    .collect(),
                None => vec![Vector3::zeros(); n],
            })
        };
        let sc = |name: &str, default: f64| -> FoamResult<Vec<f64>> {
            Ok(match field(name)? {
                Some(l) => l
                    .to_scalars()
                    .ok_or_else(|| FoamError::file(&dir.join(name), "expected numbers"))?,
                None => vec![default; n],
            })
        };
        let lab = |name: &str, default: i64| -> FoamResult<Vec<i64>> {
            Ok(match field(name)? {
                Some(l) => l
                    .to_labels()
                    .ok_or_else(|| FoamError::file(&dir.join(name), "expected integers"))?,
                None => vec![default; n],
            })
        };
        p.u = vec3("U")?;
        p.u_correct = vec3("UCorrect")?;
        p.u_turb = vec3("UTurb")?;
        p.d = sc("d", 0.0)?;
        p.d_target = sc("dTarget", 0.0)?;
        p.n_particle = sc("nParticle", 1.0)?;
        p.rho = sc("rho", 0.0)?;
        p.age = sc("age", 0.0)?;
        p.t_turb = sc("tTurb", 0.0)?;
        p.active = lab("active", 1)?.into_iter().map(|a| a != 0).collect();
        p.type_id = lab("typeId", -1)?;
        p.orig_id = lab("origId", 0)?;
        p.orig_proc = lab("origProcId", 0)?;
        p.x = vec![Vector3::zeros(); n];
        p.particle_count = particle_count(time_dir, cloud)?;
        Ok(p)
    }
}

/// `particleCount` of processor 0 in a time's `uniform/lagrangian/<cloud>/cloudProperties` (0 when
/// absent).
fn particle_count(time_dir: &Path, cloud: &str) -> FoamResult<i64> {
    let props = time_dir.join(format!("uniform/lagrangian/{cloud}/cloudProperties"));
    if !props.exists() {
        return Ok(0);
    }
    let f = foam::read_file(&props)?;
    match f.body.opt_dict("processor0")? {
        Some(d) => d.label_or("particleCount", 0),
        None => Ok(0),
    }
}

fn first_list<'a>(f: &'a FoamFile, path: &Path) -> FoamResult<&'a List> {
    f.items
        .iter()
        .find_map(Item::as_list)
        .ok_or_else(|| FoamError::file(path, "expected a list"))
}

/// `N{value}` when every element is equal and the format is ASCII, as OpenFOAM writes.
fn compact(ascii: bool, l: List) -> List {
    if !ascii || l.len() < 2 {
        return l;
    }
    let first = l.item(0);
    let all_equal = match &l {
        List::Scalars(v) => v.iter().all(|x| x.to_bits() == v[0].to_bits()),
        List::Labels(v) => v.iter().all(|x| *x == v[0]),
        List::Tuples { width, data } => data.chunks(*width).all(|c| c == &data[..*width]),
        _ => false,
    };
    match (all_equal, first) {
        (true, Some(v)) => List::Uniform {
            count: l.len(),
            value: Box::new(v),
        },
        _ => l,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sort_by_cell_is_stable_and_moves_every_array() {
        let mut p = Parcels::default();
        for (k, &cell) in [2usize, 0, 2, 1, 0].iter().enumerate() {
            p.push(Parcel {
                x: Vector3::new(k as f64, 0.0, 0.0),
                coords: [k as f64, 0.0, 0.0, 0.0],
                cell,
                tet_face: 10 + k,
                tet_pt: 1,
                u: Vector3::new(0.0, k as f64, 0.0),
                d: k as f64,
                rho: 1.0,
                n_particle: 1.0,
                type_id: -1,
                orig_id: 100 + k as i64,
            });
        }
        p.active[3] = false;
        let mut s = SortScratch::default();
        assert!(p.sort_by_cell(3, &mut s));
        assert_eq!(p.cell, vec![0, 0, 1, 2, 2]);
        // Ties keep their order: cell 0 held parcels 1 then 4, cell 2 parcels 0 then 2.
        assert_eq!(p.orig_id, vec![101, 104, 103, 100, 102]);
        assert_eq!(p.tet_face, vec![11, 14, 13, 10, 12]);
        assert_eq!(p.d, vec![1.0, 4.0, 3.0, 0.0, 2.0]);
        assert_eq!(p.x[1].x, 4.0);
        assert_eq!(p.u[2].y, 3.0);
        assert_eq!(p.coords[3][0], 0.0);
        assert_eq!(p.active, vec![true, true, false, true, true]);
        assert!(!p.sort_by_cell(3, &mut s), "already in cell order");
    }

    #[test]
    fn lagrangian_files_round_trip_ascii_and_binary() {
        let mut p = Parcels::default();
        for i in 0..5 {
            p.push(Parcel {
                x: Vector3::new(0.1 * i as f64, 0.2, 0.3),
                coords: [0.25, 0.25, 0.125, 0.375],
                cell: i,
                tet_face: 2 * i,
                tet_pt: 1,
                u: Vector3::new(1.0, 0.0, -0.1 * i as f64),
                d: 0.014,
                rho: 2600.0,
                n_particle: 1.0,
                type_id: -1,
                orig_id: i as i64,
            });
        }
        p.active[3] = false;
        for (k, format) in [Format::Ascii, Format::Binary].into_iter().enumerate() {
            let case = std::env::temp_dir().join(format!("cf-parcels-{}-{k}", std::process::id()));
            let _ = std::fs::remove_dir_all(&case);
            std::fs::create_dir_all(&case).unwrap();
            let td = TimeDir::begin(&case, "0.1").unwrap();
            let opts = WriteOptions {
                format,
                precision: 0,
                compress: false,
            };
            p.write(&td, "kinematicCloud", "0.1", &opts).unwrap();
            let dir = td.commit().unwrap();
            let q = Parcels::read(&dir, "kinematicCloud").unwrap();
            assert_eq!(q.len(), 5);
            assert_eq!(q.coords, p.coords);
            assert_eq!(
                (q.cell.clone(), q.tet_face.clone()),
                (p.cell.clone(), p.tet_face.clone())
            );
            assert_eq!(q.u, p.u);
            assert_eq!(q.d, p.d);
            assert_eq!(q.active, p.active);
            assert_eq!(q.orig_id, p.orig_id);
            let text = std::fs::read_to_string(dir.join("lagrangian/kinematicCloud/d"))
                .unwrap_or_default();
            if format == Format::Ascii {
                assert!(text.contains("5{0.014}"), "{text}");
            }
            let _ = std::fs::remove_dir_all(&case);
        }
    }
}
