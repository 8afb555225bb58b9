//! `shape = "file"`: a rod whose points (and optionally triads) are the
//! rows of a CSV in the rod snapshot format (`rows` reads it).

use super::{Fit, Intrinsic, RodKeys, RodSpec, Rules, Values};
use crate::rod::{Material, Rod, frame_along};
use crate::scene::checks::Problems;
use glam::DVec3;
use std::path::Path;
use std::sync::Arc;

mod rows;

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
    pub(in crate::scene) fn load(&mut self, base: &Path) -> Result<usize, String> {
        let closed = self.closed();
        let d = rows::read(&base.join(&self.path), closed)?;
        let l = d.x.len();
        let segs = if closed { l } else { l - 1 };
        self.contour_length = Some((0..segs).map(|k| d.x[k].distance(d.x[(k + 1) % l])).sum());
        self.data = Some(Arc::new(d));
        Ok(l)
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

    fn intrinsic(&self) -> Option<&Intrinsic> {
        Some(&self.intrinsic)
    }

    /// The file's own problems are found when it is read.
    fn check(&self, _p: &mut Problems, _key: &str, _rod: &RodSpec) {}

    fn fit(&self, key: &str) -> Fit {
        Fit {
            key: format!("{key}.path"),
            lead: format!("{key}.path = \"{}\"", self.path),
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

    fn build(&self, _points: usize, m: Material, _center: DVec3, ds: f64) -> Rod {
        let closed = self.closed();
        let (x, triad) = match &self.data {
            Some(d) => {
                let x = d.x.clone();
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
