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
