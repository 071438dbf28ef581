//! Files whose *structure* is hostile (issue 34, rows 5–19): built on purpose, because random
//! mutation never reaches them. Each runs the binary under a 60 s hang guard (a guard, not a
//! timing) and asserts the exit code, one line on stderr for a refusal, no raw control
//! character on either stream, the child's peak RSS (wait4) under 256 MB, the input unchanged
//! and no `.cobble-` temporary left.

use std::path::{Path, PathBuf};

use super::builders::{f64_bytes, mdf_simple, tdms_segment, Mdf4, Obj, Val, F64, I16};
use crate::common::guarded::{self, Run};

/// A folder with one input file, checked unchanged (and free of temporaries) at the end.
struct Input {
    dir: tempfile::TempDir,
    path: PathBuf,
    bytes: Vec<u8>,
}

impl Input {
    fn new(name: &str, bytes: Vec<u8>) -> Input {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        Input { dir, path, bytes }
    }
    fn arg(&self) -> String {
        self.path.display().to_string()
    }
    /// Runs `args` (`LOG` stands for the input) and checks the exit code and the common rules.
    fn check(&self, args: &[&str], code: i32) -> Run {
        let log = self.arg();
        let args: Vec<&str> = args
            .iter()
            .map(|&a| if a == "LOG" { log.as_str() } else { a })
            .collect();
        let r = guarded::check(&args, code);
        let what = format!("cobble {args:?}");
        assert_eq!(
            std::fs::read(&self.path).unwrap(),
            self.bytes,
            "{what}: input changed"
        );
        assert!(no_temporaries(self.dir.path()), "{what}: a temporary left");
        r
    }
}

fn no_temporaries(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().all(|e| {
        !e.unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(".cobble-")
    })
}

/// A TDMS file of one group `g` with channel `p_aft` (f64, `n` values) and extra properties.
fn tdms_one(
    n: usize,
    channel_props: Vec<(String, Val)>,
    file_props: Vec<(String, Val)>,
) -> Vec<u8> {
    let mut root = Obj::new("/");
    root.props = file_props;
    let mut ch = Obj::new("/'g'/'p_aft'").data(F64, n as u64);
    ch.props = channel_props;
    let raw = f64_bytes((0..n).map(|i| (i as f64 * 0.1).sin()));
    tdms_segment(&[root, Obj::new("/'g'"), ch], &raw)
}

fn wf(inc: f64, t0: f64) -> Vec<(String, Val)> {
    vec![
        ("wf_increment".into(), Val::F64(inc)),
        ("wf_start_offset".into(), Val::F64(t0)),
    ]
}

#[test]
fn row05_a_deflated_block_that_claims_256_mib_inflates_in_pieces() {
    // one-byte records, 2^28 of them: 256 MiB of zeros deflate to about 260 KB
    let n: usize = 1 << 28;
    let mut m = Mdf4::new();
    let cn = m.channel(0, "p_aft", 0, 0, 0, 0, 0, 8);
    let dz = m.dz(&vec![0u8; n]);
    let cg = m.group(0, cn, "bomb", 0, n as u64, 1);
    let dg = m.data_group(0, cg, dz, 0);
    let input = Input::new("bomb.mf4", m.finish(dg));
    assert!(input.bytes.len() < 1 << 20, "{} bytes", input.bytes.len());
    let r = input.check(&["info", "LOG", "--fs", "1000"], 0);
    assert!(
        r.stdout.contains(&format!("samples    {n} at")),
        "{}",
        r.stdout
    );
}

#[test]
fn row05_a_deflated_block_that_inflates_to_more_than_it_claims_is_refused() {
    use std::io::Write;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(&[0u8; 4096]).unwrap();
    let packed = z.finish().unwrap();
    let mut m = Mdf4::new();
    let cn = m.channel(0, "p_aft", 0, 0, 0, 0, 0, 8);
    let dz = m.dz_claiming(1000, &packed);
    let cg = m.group(0, cn, "g", 0, 1000, 1);
    let dg = m.data_group(0, cg, dz, 0);
    let input = Input::new("more.mf4", m.finish(dg));
    let r = input.check(&["info", "LOG", "--fs", "10"], 2);
    assert!(
        r.stderr
            .contains("inflates to more than 1000 bytes, the block says 1000"),
        "{}",
        r.stderr
    );
}

#[test]
fn row06_five_hundred_one_bit_channels_in_a_one_byte_record() {
    let n: usize = 1_100_000;
    let mut m = Mdf4::new();
    let mut next = 0;
    for k in (0..500).rev() {
        next = m.channel(next, &format!("bit{k}"), 0, 0, 0, (k % 8) as u8, 0, 1);
    }
    let recs: Vec<u8> = (0..n).map(|i| (i % 251) as u8).collect();
    let dt = m.block("DT", &[], &recs);
    let cg = m.group(0, next, "bits", 0, n as u64, 1);
    let dg = m.data_group(0, cg, dt, 0);
    let input = Input::new("bits.mf4", m.finish(dg));
    let r = input.check(&["info", "LOG", "--fs", "100"], 0);
    assert!(
        r.stdout.contains(&format!("samples    {n} at")),
        "{}",
        r.stdout
    );
    assert_eq!(
        r.stdout.lines().filter(|l| l.starts_with("bit")).count(),
        500
    );
}

#[test]
fn row07_long_block_chains_are_walked_in_linear_time() {
    // 250 000 data groups without channel groups, then the one with the channels
    let mut m = Mdf4::new();
    let p = m.channel(0, "p_aft", 0, 0, 4, 0, 0, 64);
    let dt = m.block("DT", &[], &f64_bytes((0..100).map(f64::from)));
    let cg = m.group(0, p, "real", 0, 100, 8);
    let mut next = m.data_group(0, cg, dt, 0);
    for _ in 0..250_000 {
        next = m.data_group(next, 0, 0, 0);
    }
    let input = Input::new("chain.mf4", m.finish(next));
    let r = input.check(&["info", "LOG", "--fs", "10"], 0);
    assert!(r.stdout.contains("samples    100 at"), "{}", r.stdout);

    // 100 000 data lists of one data block each
    let mut m = Mdf4::new();
    let p = m.channel(0, "p_aft", 0, 0, 4, 0, 0, 64);
    let mut lists = Vec::new();
    for i in 0..100_000u32 {
        let dt = m.block("DT", &[], &f64_bytes([f64::from(i)]));
        let mut d = vec![0u8; 4];
        d.extend(1u32.to_le_bytes());
        d.extend(8u64.to_le_bytes());
        lists.push(m.block("DL", &[0, dt], &d));
    }
    for w in lists.windows(2) {
        m.link(w[0], 0, w[1]);
    }
    let cg = m.group(0, p, "listed", 0, 100_000, 8);
    let dg = m.data_group(0, cg, lists[0], 0);
    let input = Input::new("lists.mf4", m.finish(dg));
    let r = input.check(&["info", "LOG", "--fs", "10"], 0);
    assert!(r.stdout.contains("samples    100000 at"), "{}", r.stdout);

    // 100 000 channel groups in one unsorted data group (4-byte record ids)
    let mut m = Mdf4::new();
    let mut next = 0;
    for id in (2..100_002u64).rev() {
        next = m.group(next, 0, "", id, 0, 4);
    }
    let p = m.channel(0, "p_aft", 0, 0, 4, 0, 0, 64);
    let mut recs = Vec::new();
    for i in 0..50u32 {
        recs.extend(1u32.to_le_bytes());
        recs.extend(f64::from(i).to_le_bytes());
        recs.extend(77_777u32.to_le_bytes());
        recs.extend([0u8; 4]);
    }
    let dt = m.block("DT", &[], &recs);
    let cg = m.group(next, p, "cushion", 1, 50, 8);
    let dg = m.data_group(0, cg, dt, 4);
    let input = Input::new("groups.mf4", m.finish(dg));
    let r = input.check(&["info", "LOG", "--fs", "10"], 0);
    assert!(r.stdout.contains("samples    50 at"), "{}", r.stdout);
}

#[test]
fn row11_a_block_shorter_than_its_type_is_refused_not_read_as_zeros() {
    let mut bytes = mdf_simple("g", 10, 10.0);
    // cut the channel group's data from 32 to 16 bytes (its length field says so)
    let at = bytes.windows(4).position(|w| w == b"##CG").unwrap();
    let len = u64::from_le_bytes(bytes[at + 8..at + 16].try_into().unwrap());
    bytes[at + 8..at + 16].copy_from_slice(&(len - 16).to_le_bytes());
    let input = Input::new("short.mf4", bytes);
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr
            .contains("##CG block with 16 data bytes and 6 links; expected at least 32 and 6"),
        "{}",
        r.stderr
    );
    // a data block claiming 2^64 - 512 links (found by fuzzing)
    let mut bytes = mdf_simple("g", 10, 10.0);
    let at = bytes.windows(4).position(|w| w == b"##DT").unwrap();
    bytes[at + 16..at + 24].copy_from_slice(&(u64::MAX - 511).to_le_bytes());
    let input = Input::new("links.mf4", bytes);
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr
            .contains("block of 184 bytes with 18446744073709551104 links; corrupt block header"),
        "{}",
        r.stderr
    );
}

#[test]
fn row19_group_n_always_names_the_nth_group() {
    let mut m = Mdf4::new();
    let mk = |m: &mut Mdf4, name: &str, scale: f64, next: u64| {
        let p = m.channel(0, "p_aft", 0, 0, 4, 0, 0, 64);
        let dt = m.block("DT", &[], &f64_bytes((0..20).map(|i| scale * f64::from(i))));
        let cg = m.group(0, p, name, 0, 20, 8);
        m.data_group(next, cg, dt, 0)
    };
    let second = mk(&mut m, "Housekeeping", 2.0, 0);
    let first = mk(&mut m, "Cushion", 1.0, second);
    let input = Input::new("named.mf4", m.finish(first));
    let one = input.check(&["info", "LOG", "--fs", "10", "--group", "group 1"], 0);
    let by_name = input.check(&["info", "LOG", "--fs", "10", "--group", "Housekeeping"], 0);
    assert_eq!(one.stdout, by_name.stdout);
    let r = input.check(&["info", "LOG", "--fs", "10", "--group", "group 2"], 2);
    assert!(r.stderr.contains("or group 0 to group 1"), "{}", r.stderr);
}

fn scale_props(count: f64, source: f64) -> Vec<(String, Val)> {
    vec![
        ("NI_Number_Of_Scales".into(), Val::F64(count)),
        ("NI_Scale[0]_Scale_Type".into(), Val::Text("Linear".into())),
        ("NI_Scale[0]_Linear_Slope".into(), Val::F64(2.0)),
        ("NI_Scale[0]_Linear_Y_Intercept".into(), Val::F64(0.0)),
        ("NI_Scale[0]_Linear_Input_Source".into(), Val::F64(source)),
    ]
}

#[test]
fn row08_row14_scale_chains_are_bounded_by_the_scales_present() {
    let mut props = wf(0.01, 0.0);
    props.extend(scale_props(1e18, 0.0));
    let input = Input::new("count.tdms", tdms_one(100, props, vec![]));
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr
            .contains("NI_Number_Of_Scales a whole number of scales, at most the 1"),
        "{}",
        r.stderr
    );

    let mut props = wf(0.01, 0.0);
    props.extend(scale_props(1.0, 0.0));
    let input = Input::new("loop.tdms", tdms_one(100, props, vec![]));
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr.contains("is reached twice (a loop)"),
        "{}",
        r.stderr
    );

    let mut props = wf(0.01, 0.0);
    props.push((
        "NI_Scale[18446744073709551615]_Scale_Type".into(),
        Val::Text("Linear".into()),
    ));
    let input = Input::new("index.tdms", tdms_one(100, props, vec![]));
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr.contains("found NI_Scale[18446744073709551615]"),
        "{}",
        r.stderr
    );

    // the same chain with raw data as its source applies
    let mut props = wf(0.01, 0.0);
    props.extend(scale_props(1.0, 4_294_967_295.0));
    let input = Input::new("ok.tdms", tdms_one(100, props, vec![]));
    input.check(&["info", "LOG"], 0);
}

#[test]
fn row09_a_hundred_thousand_groups_or_channels_in_one_segment() {
    let mut objs = vec![Obj::new("/")];
    for g in 0..100_000 {
        objs.push(Obj::new(&format!("/'g{g}'")));
        objs.push(Obj::new(&format!("/'g{g}'/'x'")));
    }
    objs.push(Obj::new("/'cushion'"));
    objs.push(
        Obj::new("/'cushion'/'p_aft'")
            .data(F64, 50)
            .prop("wf_increment", Val::F64(0.01)),
    );
    let input = Input::new(
        "groups.tdms",
        tdms_segment(&objs, &f64_bytes((0..50).map(f64::from))),
    );
    let r = input.check(&["info", "LOG"], 0);
    assert!(r.stdout.contains("samples    50 at"), "{}", r.stdout);

    let mut objs = vec![Obj::new("/"), Obj::new("/'g'")];
    for c in 0..100_000 {
        objs.push(
            Obj::new(&format!("/'g'/'c{c}'"))
                .data(F64, 2)
                .prop("wf_increment", Val::F64(0.01)),
        );
    }
    let raw = f64_bytes((0..200_000).map(f64::from));
    let input = Input::new("channels.tdms", tdms_segment(&objs, &raw));
    let r = input.check(&["info", "LOG"], 0);
    let rows = r
        .stdout
        .lines()
        .filter(|l| l.starts_with('c') && l[1..2].chars().all(|c| c.is_ascii_digit()))
        .count();
    assert_eq!(rows, 100_000);
}

#[test]
fn row10_one_segment_of_twenty_million_values_in_constant_memory() {
    let n: u64 = 20_000_000;
    let raw: Vec<u8> = (0..n)
        .flat_map(|i| ((i % 2000) as i16 - 1000).to_le_bytes())
        .collect();
    let ch = Obj::new("/'g'/'p_aft'")
        .data(I16, n)
        .prop("wf_increment", Val::F64(0.001));
    let input = Input::new("big.tdms", tdms_segment(&[Obj::new("/'g'"), ch], &raw));
    let r = input.check(&["info", "LOG"], 0);
    assert!(
        r.stdout
            .contains(&format!("samples    {n} at 1000.000000 Hz")),
        "{}",
        r.stdout
    );
}

#[test]
fn row13_waveform_time_bases_that_no_daq_writes() {
    for (inc, t0, needle) in [
        (0.01, f64::INFINITY, "wf_start_offset"),
        (0.01, 1e300, "wf_start_offset"),
        (1e-300, 0.0, "wf_increment"),
        (1e300, 0.0, "wf_increment"),
        (0.0, 0.0, "wf_increment"),
    ] {
        let input = Input::new("tb.tdms", tdms_one(100, wf(inc, t0), vec![]));
        let r = input.check(&["info", "LOG"], 2);
        assert!(r.stderr.contains(needle), "{inc} {t0}: {}", r.stderr);
    }
    // a time channel at 50 Hz beside wf_increment = 0.01 s
    let n = 200u64;
    let t = Obj::new("/'g'/'time_s'").data(F64, n);
    let p = Obj::new("/'g'/'p_aft'")
        .data(F64, n)
        .prop("wf_increment", Val::F64(0.01));
    let mut raw = f64_bytes((0..n).map(|i| i as f64 / 50.0));
    raw.extend(f64_bytes((0..n).map(|i| i as f64)));
    let input = Input::new("both.tdms", tdms_segment(&[Obj::new("/'g'"), t, p], &raw));
    let r = input.check(&["info", "LOG"], 2);
    assert!(
        r.stderr.contains("the step of the time column, 0.02 s"),
        "{}",
        r.stderr
    );
}

#[test]
fn row12_info_escapes_what_a_file_says() {
    let notes = "evil\u{1b}[2J\nspeed 45 kn".to_string();
    let input = Input::new(
        "notes.tdms",
        tdms_one(
            100,
            wf(0.01, 0.0),
            vec![
                ("notes".into(), Val::Text(notes)),
                ("who\u{7}".into(), Val::U32(1)),
            ],
        ),
    );
    let r = input.check(&["info", "LOG"], 0);
    assert!(
        r.stdout.contains("evil\\u{1b}[2J\\nspeed 45 kn"),
        "{}",
        r.stdout
    );
    assert!(
        !r.stdout.lines().any(|l| l.starts_with("speed 45")),
        "{}",
        r.stdout
    );
}

#[test]
fn row18_gaps_that_leave_no_run_as_long_as_a_segment() {
    let mut csv = String::from("time_s,p_aft\n");
    for run in 0..50 {
        for i in 0..100 {
            let t = run as f64 * 20.0 + i as f64 * 0.01;
            csv.push_str(&format!("{t},{}\n", (i as f64).sin()));
        }
    }
    let input = Input::new("gapped.csv", csv.into_bytes());
    let dir = input.dir.path().join("out.csv");
    let out = dir.display().to_string();
    let r = input.check(
        &[
            "spectra",
            "LOG",
            "--gaps",
            "split",
            "--nperseg",
            "256",
            "--out",
            &out,
        ],
        2,
    );
    assert!(
        r.stderr.contains(
            "no run between the 49 gaps is as long as one segment of nperseg = 256 (longest 100 samples)"
        ),
        "{}",
        r.stderr
    );
    assert!(!dir.exists());
}
