//! The PyWavelets fixtures of `tests/fixtures/cwt` (written by
//! `scripts/make_cwt_fixtures.py`), shared by `cwt_golden.rs` and
//! `gpu_vs_cpu.rs`.
//!
//! The list of cases is explicit: a listed file that is missing fails the
//! test that asks for the set (naming the file), and so does a file in the
//! directory that is not listed, so that a new or renamed fixture cannot be
//! skipped or ignored without a test failing.

use std::collections::BTreeSet;
use std::path::PathBuf;

/// One fixture case of `scripts/make_cwt_fixtures.py`: `NAME.x.npy`,
/// `NAME.scales.npy`, `NAME.coef.npy` and, when `norm`, `NAME.norm.npy`.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    pub name: &'static str,
    /// Whether the case has a normalised reference (`NAME.norm.npy`); the
    /// script writes none for a single sample, which is constant.
    pub norm: bool,
}

/// Every case the script writes, in its order.
pub const CASES: [Case; 5] = [
    Case {
        name: "short",
        norm: true,
    },
    Case {
        name: "prime",
        norm: true,
    },
    Case {
        name: "odd",
        norm: true,
    },
    Case {
        name: "bench",
        norm: true,
    },
    Case {
        name: "one",
        norm: false,
    },
];

/// The fixture files that are not per-case arrays (the wavelet × precision
/// set of [`WAVELET_SET`] included).
const OTHER_FILES: [&str; 11] = [
    "meta.json",
    "too_small.json",
    "wavelets.x.npy",
    "wavelets.scales.npy",
    "wavelets.json",
    "wavelets.p10.npy",
    "wavelets.p12.npy",
    "wavelets.p14.npy",
    "complex.json",
    "complex.p10.npy",
    "complex.p12.npy",
];

/// The wavelet × precision set of the script: `wavelets.pP.npy` is
/// `[wavelets, signals, scales, samples]` of `pywt.cwt(x, scales, name,
/// precision=P)`, wavelets in this order (also listed in `wavelets.json`).
pub const WAVELET_SET: [&str; 10] = [
    "morl", "mexh", "gaus1", "gaus2", "gaus3", "gaus4", "gaus5", "gaus6", "gaus7", "gaus8",
];
/// The precisions of the wavelet set.
pub const WAVELET_PRECISIONS: [u32; 3] = [10, 12, 14];

/// The complex set of the script: `complex.pP.npy` is complex128
/// `[wavelets, signals, scales, samples]` of `pywt.cwt(x, scales, name,
/// precision=P)` on the wavelet set's signals and scales (also listed in
/// `complex.json`).
pub const COMPLEX_SET: [&str; 5] = [
    "cmor1.5-1.0",
    "cmor0.7-2.5",
    "shan1.5-1.0",
    "fbsp2-1.0-0.5",
    "fbsp3-0.4-1.25",
];
/// The precisions of the complex set.
pub const COMPLEX_PRECISIONS: [u32; 2] = [10, 12];

/// One (complex wavelet, precision) reference: as [`WaveletRef`], the
/// coefficients complex.
#[allow(dead_code)] // read by cwt_golden and gpu_vs_cpu, not by every test that includes common
pub struct ComplexRef {
    pub name: &'static str,
    pub spec: driveby::cwt::KernelSpec,
    pub n: usize,
    pub x: Vec<f64>,
    pub scales: Vec<f64>,
    pub want: Vec<rustfft::num_complex::Complex<f64>>,
}

/// The wavelet names a set's JSON lists, checked against `expected`.
fn check_listed(json: &str, expected: &[&str]) {
    let listed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture(json)).expect(json))
            .unwrap_or_else(|e| panic!("{json}: {e}"));
    let names: Vec<&str> = listed["wavelets"]
        .as_array()
        .expect("wavelets list")
        .iter()
        .map(|v| v.as_str().expect("name"))
        .collect();
    assert_eq!(names, expected, "{json} order");
}

/// Every (complex wavelet, precision) reference of the complex set.
#[allow(dead_code)]
pub fn complex_refs() -> Vec<ComplexRef> {
    let (xs, x) = load("wavelets.x.npy");
    let (_, scales) = load("wavelets.scales.npy");
    check_listed("complex.json", &COMPLEX_SET);
    let mut out = Vec::new();
    for p in COMPLEX_PRECISIONS {
        let name = format!("complex.p{p}.npy");
        let bytes = std::fs::read(fixture(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let shape: Vec<usize> = npy.shape().iter().map(|&s| s as usize).collect();
        assert_eq!(shape, vec![COMPLEX_SET.len(), xs[0], scales.len(), xs[1]]);
        let all: Vec<rustfft::num_complex::Complex<f64>> =
            npy.into_vec().unwrap_or_else(|e| panic!("{name}: {e}"));
        let per = all.len() / COMPLEX_SET.len();
        for (w, name) in COMPLEX_SET.iter().enumerate() {
            out.push(ComplexRef {
                name,
                spec: driveby::cwt::KernelSpec::new(
                    name.parse().expect("wavelet name"),
                    driveby::cwt::Precision::new("precision", p as i64).expect("precision"),
                ),
                n: xs[1],
                x: x.clone(),
                scales: scales.clone(),
                want: all[w * per..(w + 1) * per].to_vec(),
            });
        }
    }
    out
}

/// One (wavelet, precision) reference of the wavelet set: its kernel spec,
/// the input `[signals × n]`, the scales, and the float64 coefficients
/// `[signals × scales × n]`.
pub struct WaveletRef {
    #[allow(dead_code)] // read by cwt_golden, not by gpu_vs_cpu
    pub name: &'static str,
    pub spec: driveby::cwt::KernelSpec,
    pub n: usize,
    pub x: Vec<f64>,
    pub scales: Vec<f64>,
    pub want: Vec<f64>,
}

/// Every (wavelet, precision) reference of the wavelet set.
pub fn wavelet_refs() -> Vec<WaveletRef> {
    let (xs, x) = load("wavelets.x.npy");
    let (_, scales) = load("wavelets.scales.npy");
    check_listed("wavelets.json", &WAVELET_SET);
    let mut out = Vec::new();
    for p in WAVELET_PRECISIONS {
        let (shape, all) = load(&format!("wavelets.p{p}.npy"));
        assert_eq!(shape, vec![WAVELET_SET.len(), xs[0], scales.len(), xs[1]]);
        let per = all.len() / WAVELET_SET.len();
        for (w, name) in WAVELET_SET.iter().enumerate() {
            let spec = driveby::cwt::KernelSpec::new(
                name.parse().expect("wavelet name"),
                driveby::cwt::Precision::new("precision", p as i64).expect("precision"),
            );
            out.push(WaveletRef {
                name,
                spec,
                n: xs[1],
                x: x.clone(),
                scales: scales.clone(),
                want: all[w * per..(w + 1) * per].to_vec(),
            });
        }
    }
    out
}

/// `pywt.central_frequency(name, precision=p)` and the frequencies (Hz)
/// `pywt.cwt` returned with `sampling_period = 0.01` s, from `wavelets.json`.
#[allow(dead_code)] // used by cwt_golden, not by gpu_vs_cpu
pub fn wavelet_frequencies(name: &str, p: u32) -> (f64, Vec<f64>) {
    frequencies_in("wavelets.json", name, p)
}

/// As [`wavelet_frequencies`], for a wavelet of the complex set (`complex.json`).
#[allow(dead_code)]
pub fn complex_frequencies(name: &str, p: u32) -> (f64, Vec<f64>) {
    frequencies_in("complex.json", name, p)
}

/// The centre frequency and frequencies of `name` at precision `p` in a
/// set's JSON.
#[allow(dead_code)]
fn frequencies_in(json: &str, name: &str, p: u32) -> (f64, Vec<f64>) {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture(json)).expect(json))
            .unwrap_or_else(|e| panic!("{json}: {e}"));
    let e = &v["central"][format!("{name}/{p}")];
    (
        e["central_frequency"].as_f64().expect("central_frequency"),
        e["frequencies_hz"]
            .as_array()
            .expect("frequencies")
            .iter()
            .map(|f| f.as_f64().expect("frequency"))
            .collect(),
    )
}

impl Case {
    /// The reference variants of this case: `(suffix, normalize)`.
    pub fn variants(self) -> impl Iterator<Item = (&'static str, bool)> {
        [("coef", false), ("norm", true)]
            .into_iter()
            .filter(move |&(_, normalize)| !normalize || self.norm)
    }

    /// The files this case consists of.
    pub fn files(self) -> Vec<String> {
        let mut files = vec![
            format!("{}.x.npy", self.name),
            format!("{}.scales.npy", self.name),
        ];
        files.extend(
            self.variants()
                .map(|(s, _)| format!("{}.{s}.npy", self.name)),
        );
        files
    }
}

pub fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cwt")
}

pub fn fixture(name: &str) -> PathBuf {
    fixture_dir().join(name)
}

/// Panics unless `tests/fixtures/cwt` holds exactly the listed files: names
/// every missing one and every one not in [`CASES`] / the other known files.
pub fn check_fixture_set() {
    let dir = fixture_dir();
    let expected: BTreeSet<String> = CASES
        .iter()
        .flat_map(|c| c.files())
        .chain(OTHER_FILES.iter().map(|s| s.to_string()))
        .collect();
    let present: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let entry = entry.unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            entry.file_name().to_string_lossy().into_owned()
        })
        .collect();
    // The script's own case list (`"NAME": (n, count, scales),` lines of its
    // `cases` dict) must be the same, so that a case added there fails here
    // even before its files are regenerated.
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/make_cwt_fixtures.py");
    let text =
        std::fs::read_to_string(&script).unwrap_or_else(|e| panic!("{}: {e}", script.display()));
    let in_script: BTreeSet<&str> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix('"')?.split_once("\": ("))
        .map(|(name, _)| name)
        .collect();
    let listed: BTreeSet<&str> = CASES.iter().map(|c| c.name).collect();
    assert_eq!(
        in_script,
        listed,
        "the cases of {} differ from CASES in tests/common/mod.rs",
        script.display()
    );
    let missing: Vec<&String> = expected.difference(&present).collect();
    let unlisted: Vec<&String> = present.difference(&expected).collect();
    assert!(
        missing.is_empty() && unlisted.is_empty(),
        "{}: missing fixture files {missing:?}; files not in the test's list {unlisted:?} \
         (regenerate with scripts/make_cwt_fixtures.py, or add the case to CASES in \
         tests/common/mod.rs)",
        dir.display()
    );
}

/// Reads an f64 `.npy` fixture: (shape, values). Panics naming the file when
/// it is missing or unreadable.
pub fn load(name: &str) -> (Vec<usize>, Vec<f64>) {
    let path = fixture(name);
    let bytes = std::fs::read(&path)
        .unwrap_or_else(|e| panic!("fixture {} missing or unreadable: {e}", path.display()));
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap_or_else(|e| panic!("{name}: {e}"));
    let shape = npy.shape().iter().map(|&s| s as usize).collect();
    (
        shape,
        npy.into_vec().unwrap_or_else(|e| panic!("{name}: {e}")),
    )
}
