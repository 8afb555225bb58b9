//! `shape = "file"`: a rod whose points (and optionally triads) are the
//! rows of a CSV in the rod snapshot format (`rows` reads it).

use super::{Fit, Intrinsic, RodKeys, RodSpec, Rules, Values};
use crate::rod::{Material, Rod, frame_along};
use crate::scene::checks::{Problems, ok_pos};
use crate::scene::text::{approx, echo, num};
use glam::DVec3;
use std::path::Path;
use std::sync::Arc;

mod rows;

/// Shortest segment of a rod file, as a fraction of the grid spacing h.
const MIN_SEGMENT_OF_H: f64 = 1e-6;

pub use rows::ROD_HEADER;

/// The file rod's keys beyond the common ones.
pub(super) const KEYS: &[&str] = &["path", "closed", "intrinsic_curvature", "intrinsic_twist"];

#[derive(Clone, Debug, PartialEq)]
pub struct FileSpec {
    /// The CSV, relative to the scene file.
    pub path: String,
    /// Whether the last point joins the first.
    pub closed: Option<bool>,
    /// The polygon's length, cm (filled in when the file is read, so a
    /// resumed run rebuilds Δs without the file).
    pub contour_length: Option<f64>,
    pub intrinsic: Intrinsic,
    /// The rows read (not recorded: run.json and checkpoints keep the path,
    /// the count and the length).
    pub data: Option<Arc<RodData>>,
}

/// Points and (optionally) triads read for a `shape = "file"` rod.
#[derive(Clone, Debug, PartialEq)]
pub struct RodData {
    pub x: Vec<DVec3>,
    pub triad: Option<Vec<glam::DMat3>>,
    /// The file's line of each point (1-based), for the checks that need
    /// the box and name the line.
    pub line: Vec<u64>,
}

impl FileSpec {
    /// The keys of a file rod's table (the rows are read later, by
    /// [`FileSpec::load`]).
    pub(super) fn read(k: &mut RodKeys) -> FileSpec {
        let intrinsic = k.intrinsic();
        FileSpec {
            path: k.text("path", true, "a file path").unwrap_or_default(),
            closed: k.flag("closed"),
            contour_length: None,
            intrinsic,
            data: None,
        }
    }

    /// Read the rows of `path` (relative to `base`); the number of points,
    /// or one line saying what is wrong with the file.
    ///
    /// An absolute path is refused: a scene and its rod files are one unit
    /// that is moved, shared and archived with its runs (run.json records
    /// the path as written), and an absolute path names one machine's files
    /// — in a scene from someone else, perhaps `/etc/passwd`.
    pub(in crate::scene) fn load(&mut self, base: &Path) -> Result<usize, String> {
        let given = Path::new(&self.path);
        if given.has_root() || given.is_absolute() {
            return Err(
                "an absolute path; a rod file's path is relative to the scene file's folder \
                 (so a scene and its rod files move and are shared together, and a scene cannot \
                 name files of the machine it runs on); copy the file beside the scene, or write \
                 its path relative to the scene's folder (../ is allowed)"
                    .into(),
            );
        }
        let closed = self.closed();
        let d = rows::read(&base.join(&self.path), closed)?;
        Ok(self.keep(d))
    }

    /// Take rows given in memory (no file: `path` stays empty), checked as
    /// a file's are; `shown` names them in messages. The number of points.
    pub fn take_rows(
        &mut self,
        x: Vec<DVec3>,
        triad: Option<Vec<glam::DMat3>>,
        shown: &str,
    ) -> Result<usize, String> {
        let d = rows::from_memory(x, triad, self.closed(), shown)?;
        Ok(self.keep(d))
    }

    fn keep(&mut self, d: RodData) -> usize {
        let l = d.x.len();
        let segs = if self.closed() { l } else { l - 1 };
        self.contour_length = Some((0..segs).map(|k| d.x[k].distance(d.x[(k + 1) % l])).sum());
        self.data = Some(Arc::new(d));
        l
    }
}

impl Rules for FileSpec {
    fn closed(&self) -> bool {
        self.closed.unwrap_or(false)
    }

    fn ds(&self, segments: f64) -> f64 {
        self.contour_length.unwrap_or(f64::NAN) / segments
    }

    fn extent(&self) -> f64 {
        match &self.data {
            Some(d) => {
                let (lo, hi) = d.x.iter().fold(
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                    |(lo, hi), p| (lo.min(*p), hi.max(*p)),
                );
                (hi - lo).length()
            }
            None => f64::NAN,
        }
    }

    fn points_known(&self) -> bool {
        self.data.is_some()
    }

    fn points_settable(&self) -> bool {
        false
    }

    fn intrinsic(&self) -> Option<&Intrinsic> {
        Some(&self.intrinsic)
    }

    /// The file's own problems are found when it is read.
    fn check(&self, _p: &mut Problems, _key: &str, _rod: &RodSpec) {}

    fn fit(&self, key: &str) -> Fit {
        Fit {
            key: format!("{key}.path"),
            lead: format!("{key}.path = \"{}\"", echo(&self.path, 120)),
            rule: "the points' diameter + 4·delta_width < domain.length",
        }
    }

    fn precision_inputs(&self) -> (Values, Values) {
        let signed = self.intrinsic.twist.map(|v| ("intrinsic_twist", v));
        (Vec::new(), signed.into_iter().collect())
    }

    fn ds_keys(&self, key: &str) -> Vec<(String, f64)> {
        vec![(
            format!("{key}.path"),
            self.contour_length.unwrap_or(f64::NAN),
        )]
    }

    fn check_in_box(&self, p: &mut Problems, key: &str, rod: &RodSpec, box_len: f64, h: f64) {
        let Some(d) = &self.data else { return };
        let k = format!("{key}.path");
        let lead = format!("{k} = \"{}\"", echo(&self.path, 120));
        if ok_pos(box_len) {
            // Positions are box coordinates, stored unwrapped: far outside
            // the box the f64 step is absorbed (at x = 1e15 a rod never
            // moves). One box length around it holds any rod that fits the
            // box wherever it was cut; a file that only gives the shape
            // (center set) may sit anywhere f64 still keeps 10 digits of it.
            let (lo, hi, rule) = match rod.center {
                None => (
                    -box_len,
                    2.0 * box_len,
                    format!(
                        "without center, a rod file's points are box coordinates and must lie within one \
                         box length of the box, -domain.length..=2·domain.length = {}..={} cm; shift them by \
                         whole box lengths (the box is periodic, so the run is the same) or set center",
                        num(-box_len),
                        num(2.0 * box_len)
                    ),
                ),
                Some(_) => (
                    -1e6 * box_len,
                    1e6 * box_len,
                    format!(
                        "with center set, the file gives the shape only, and its coordinates must lie within \
                         10⁶ box lengths ({} cm) of 0 to keep the shape's digits; shift the points",
                        approx(1e6 * box_len)
                    ),
                ),
            };
            if let Some(i) =
                d.x.iter()
                    .position(|x| x.to_array().iter().any(|v| !(lo..=hi).contains(v)))
            {
                p.push(
                    &[&k, "domain.length", &format!("{key}.center")],
                    format!(
                        "{lead} line {}: the point ({}) is outside the box; {rule}",
                        d.line[i],
                        d.x[i].to_array().map(num).join(", ")
                    ),
                );
                return;
            }
        }
        if ok_pos(h) {
            // A segment far below the grid spacing is a repeated point to the
            // fluid, and its stretch spring b3/Δs is all but infinite.
            let min = MIN_SEGMENT_OF_H * h;
            let l = d.x.len();
            let segs = if self.closed() { l } else { l - 1 };
            // Scaled first: the square of a 1e-300 cm segment underflows.
            let len = |i: usize| {
                let v = d.x[(i + 1) % l] - d.x[i];
                let m = v.abs().max_element();
                m * (v / m).length()
            };
            if let Some(i) = (0..segs).find(|&i| len(i) < min) {
                p.push(
                    &[&k, "domain.length", "domain.cells"],
                    format!(
                        "{lead} line {}: the segment to line {} is {} cm long, shorter than 10⁻⁶ of the grid \
                         spacing h = domain.length/domain.cells = {} cm ({} cm); points must be at least that \
                         far apart (the paper keeps them about c/2 apart)",
                        d.line[i],
                        d.line[(i + 1) % l],
                        approx(len(i)),
                        approx(h),
                        approx(min)
                    ),
                );
            }
        }
    }

    fn build(&self, _points: usize, m: Material, center: Option<DVec3>, ds: f64) -> Rod {
        let closed = self.closed();
        let (x, triad) = match &self.data {
            Some(d) => {
                let mut x = d.x.clone();
                // A given center places the file's shape: its points are
                // translated so their mean is there.
                if let Some(c) = center {
                    let mean = x.iter().sum::<DVec3>() / x.len() as f64;
                    let shift = c - mean;
                    for p in &mut x {
                        *p += shift;
                    }
                }
                let triad = d.triad.clone().unwrap_or_else(|| frame_along(&x, closed));
                (x, triad)
            }
            None => (Vec::new(), Vec::new()),
        };
        Rod {
            x,
            triad,
            ds,
            material: m,
            closed,
            intrinsic: DVec3::ZERO,
        }
    }
}
