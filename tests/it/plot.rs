//! The diagnostics PNG: drawn, decodable, not blank; robust to odd input.

use ibrod::output::plot::plot_diagnostics;
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

const HEADER: &str =
    "step,time,length,elastic_energy,kinetic_energy,max_speed,cfl,twist,writhe,link,min_distance";

/// (width, height, number of distinct RGB colours) of a PNG.
fn png_stats(path: &Path) -> (u32, u32, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "colour PNG expected, got {:?}",
        info.color_type
    );
    let colours: HashSet<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, colours.len())
}

fn synthetic_csv(rows: usize) -> String {
    let mut s = format!("{HEADER},extra\n");
    for i in 0..rows {
        let t = i as f64 * 0.01;
        let e = (-t).exp();
        writeln!(
            s,
            "{i},{t},{},{e},{},{},0.1,{},{},{},{},7",
            1.0 + 0.001 * (5.0 * t).sin(),
            0.2 * (1.0 - e),
            0.5 * t,
            2.0 * e,
            2.0 * (1.0 - e),
            2.0,
            0.3 + 0.05 * (3.0 * t).cos(),
        )
        .unwrap();
    }
    s
}

fn plot(dir: &Path, csv: &str) -> anyhow::Result<(u32, u32, usize)> {
    let (c, p) = (dir.join("diagnostics.csv"), dir.join("diagnostics.png"));
    std::fs::write(&c, csv).unwrap();
    plot_diagnostics(&c, &p)?;
    Ok(png_stats(&p))
}

#[test]
fn plots_a_readable_png() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h, colours) = plot(dir.path(), &synthetic_csv(200)).unwrap();
    assert_eq!((w, h), (1400, 1000));
    // White, black text/axes, grey grid, five series colours, antialiasing.
    assert!(colours >= 8, "only {colours} colours: blank plot?");
    // Nothing but the PNG is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    // Keep a copy to look at when run with IBROD_PLOT_OUT=<path>.
    if let Ok(out) = std::env::var("IBROD_PLOT_OUT") {
        std::fs::copy(dir.path().join("diagnostics.png"), out).unwrap();
    }
}

#[test]
fn single_row_and_non_finite_values_do_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let one = format!("{HEADER}\n0,0,1,0.5,0,0,0,0.1,0.2,0.3,inf\n");
    let (_, _, colours) = plot(dir.path(), &one).unwrap();
    assert!(colours >= 3);

    let mut odd = format!("{HEADER}\n");
    odd += "0,0,NaN,NaN,NaN,0,0,NaN,NaN,NaN,NaN\n";
    odd += "1,0.1,1,1,inf,0,0,1,-inf,1,inf\n";
    odd += "2,0.2,1.01,2,3,0,0,NaN,2,1,0.5\n";
    odd += "3,NaN,1.02,2,3,0,0,1,2,1,0.5\n";
    odd += "4,0.4,1.03,1e308,-1e308,0,0,1,2,1,0.5\n";
    odd += "5,0.5,garbage,,3\n"; // a truncated last row
    plot(dir.path(), &odd).unwrap();

    // Every value non-finite: empty panels, still a PNG.
    let nothing = format!("{HEADER}\n0,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n");
    plot(dir.path(), &nothing).unwrap();
    // Header only.
    plot(dir.path(), &format!("{HEADER}\n")).unwrap();
}

#[test]
fn missing_column_is_named_in_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let csv =
        "step,time,length,elastic_energy,kinetic_energy,twist,link,min_distance\n0,0,1,1,1,1,1,1\n";
    let err = plot(dir.path(), csv).unwrap_err();
    let msg = format!("{err:#}");
    assert!(msg.contains("'writhe'"), "{msg}");
    assert!(!dir.path().join("diagnostics.png").exists());

    let err = plot(dir.path(), "").unwrap_err();
    assert!(format!("{err:#}").contains("header"), "{err:#}");
}

// ---------------------------------------------- units, tick labels, Tw vs Lk

/// A min-distance that varies only in its 7th digit (1.3954 ± 2e-7, as in
/// a quick run) gets distinct labels, each within 0.1 % of a tick step of
/// its tick; the format written before this gave "1.3954" on every tick.
#[test]
fn tick_labels_are_distinct_and_faithful_on_a_tiny_range() {
    use ibrod::output::plot::{tick_labels, tick_values};
    let cases = [
        1.3954 - 2e-7..1.3954 + 2e-7,
        1.394949 - 3e-9..1.394949 + 3e-9,
        -0.05..1.25,
        4.999999999999998 - 1e-5..5.000000000086297 + 1e-5,
        1e-7..3e-7,
        2e5..2e5 + 1.5,
        -3.0..-2.9999,
    ];
    for range in cases {
        let ticks = tick_values(range.clone(), 11);
        let labels = tick_labels(range.clone(), 11);
        assert!(ticks.len() >= 3, "{range:?}: ticks {ticks:?}");
        let distinct: HashSet<&String> = labels.iter().collect();
        assert_eq!(distinct.len(), labels.len(), "{range:?}: {labels:?}");
        let step = ticks[1] - ticks[0];
        for (v, s) in ticks.iter().zip(&labels) {
            let parsed: f64 = s
                .parse()
                .unwrap_or_else(|_| panic!("{s:?} is not a number"));
            assert!(
                (parsed - v).abs() <= 1e-3 * step,
                "{range:?}: label {s} for tick {v}"
            );
        }
    }
}

/// Pixels of the PNG within `tol` (per channel) of `c`, in the box
/// x0..x1, y0..y1.
fn count_colour(path: &Path, c: [u8; 3], tol: u8, (x0, x1, y0, y1): (u32, u32, u32, u32)) -> usize {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let mut n = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = (y * info.width + x) as usize * ch;
            if (0..3).all(|k| buf[i + k].abs_diff(c[k]) <= tol) {
                n += 1;
            }
        }
    }
    n
}

/// With Wr = 0, Tw and Lk coincide; both lines must still show in the
/// Tw/Wr/Lk panel (the upper right quarter), beyond their legend samples.
#[test]
fn tw_stays_visible_where_it_equals_lk() {
    use ibrod::output::plot::{LK_COLOR, TW_COLOR};
    let dir = tempfile::tempdir().unwrap();
    let mut csv = format!("{HEADER}\n");
    for i in 0..200 {
        let t = i as f64 * 0.05;
        let tw = 5.0 + 1e-3 * (t).sin();
        writeln!(csv, "{i},{t},1,1,0.1,0,0,{tw},0,{tw},1.3954").unwrap();
    }
    plot(dir.path(), &csv).unwrap();
    let png = dir.path().join("diagnostics.png");
    let quarter = (700, 1400, 0, 500);
    let tw = count_colour(&png, [TW_COLOR.0, TW_COLOR.1, TW_COLOR.2], 20, quarter);
    let lk = count_colour(&png, [LK_COLOR.0, LK_COLOR.1, LK_COLOR.2], 20, quarter);
    // A legend sample is 24 × ≤ 7 pixels; a line across the panel is
    // hundreds of pixels long. Measured: Tw 1500, Lk 3800 pixels.
    println!("Tw {tw} pixels, Lk {lk} pixels");
    assert!(tw > 600, "Tw line hidden: {tw} pixels of its colour");
    assert!(lk > 600, "Lk line hidden: {lk} pixels of its colour");
}
