use super::*;
use std::io::Write;

fn schema() -> ParamSchema {
    let mut s = ParamSchema::new();
    declare_core_params(&mut s);
    s.declare(ParamSpec::new(
        "Problem",
        "InitialFieldStrength",
        ParamValue::Float(1.0),
        "B0",
    ));
    s
}

fn err_of(text: &str) -> String {
    let s = schema();
    let mut p = s.defaults();
    s.apply_toml(&mut p, text, "param.toml").unwrap_err().0
}

#[test]
fn defaults_file_and_overrides_layer() {
    let s = schema();
    let mut p = s.defaults();
    assert_eq!(p.i64("Mode", "NParticles"), 64);
    s.apply_toml(&mut p, "[Mode]\nNParticles = 32\n[Time]\nTEnd = 2\n", "f")
        .unwrap();
    s.apply_override(&mut p, "Hydro.KernelEta=1.5").unwrap();
    s.apply_override(&mut p, "IO.OutDir=somewhere/else")
        .unwrap();
    assert_eq!(p.i64("Mode", "NParticles"), 32);
    assert_eq!(p.f64("Time", "TEnd"), 2.0);
    assert_eq!(p.f64("Hydro", "KernelEta"), 1.5);
    assert_eq!(p.str("IO", "OutDir"), "somewhere/else");
}

#[test]
fn printed_params_parse_back_to_the_same_values() {
    let s = schema();
    let mut p = s.defaults();
    s.apply_override(&mut p, "Time.TEnd=0.125").unwrap();
    let text = p.to_toml();
    let mut q = s.defaults();
    s.apply_toml(&mut q, &text, "printed").unwrap();
    assert_eq!(q.to_toml(), text);
    assert_eq!(q.f64("Time", "TEnd"), 0.125);
}

#[test]
fn unknown_section_and_key_name_the_nearest() {
    let e = err_of("[Hydor]\nKernelEta = 1.2\n");
    assert!(
        e.contains("unknown section [Hydor]") && e.contains("did you mean [Hydro]"),
        "{e}"
    );
    let e = err_of("[Hydro]\nKernelEtta = 1.2\n");
    assert!(
        e.contains("unknown key Hydro.KernelEtta") && e.contains("Hydro.KernelEta"),
        "{e}"
    );
    let e = err_of("[Mode]\nTEnd = 1.0\n");
    assert!(e.contains("TEnd belongs in [Time]"), "{e}");
}

#[test]
fn wrong_types_and_ranges_are_refused() {
    for (text, needle) in [
        ("[Mode]\nNParticles = 3\n", "must be ≥ 4"),
        ("[Mode]\nNParticles = 32.5\n", "expected an integer"),
        ("[Hydro]\nKernelEta = 0\n", "must lie in (0, 4]"),
        ("[Hydro]\nKernelEta = \"big\"\n", "expected a number"),
        ("[Time]\nTEnd = -1\n", "> 0"),
        ("[IO]\nOutputFileNumber = 0\n", "must lie in [1, 100000]"),
        (
            "[Hydro]\nSelectKernelType = 3\n",
            "1 (cubic spline), 2 (Wendland C2), 5 (Gaussian)",
        ),
        ("[Mode\nNParticles = 3\n", "param.toml:1:"),
        ("NParticles = 3\n", "outside any section"),
    ] {
        let e = err_of(text);
        assert!(e.contains(needle), "{text:?} gave {e:?}");
        assert!(!e.contains('\n'), "multi-line error for {text:?}: {e:?}");
    }
    let s = schema();
    let mut p = s.defaults();
    let e = s
        .apply_override(&mut p, "Hydro.KernelEta=abc")
        .unwrap_err()
        .0;
    assert!(e.contains("is not a number"), "{e}");
    let e = s.apply_override(&mut p, "KernelEta=1").unwrap_err().0;
    assert!(e.contains("Section.Key=VALUE"), "{e}");
}

#[test]
fn missing_file_is_named() {
    let e = schema()
        .resolve(Some(std::path::Path::new("/nonexistent/param.toml")), &[])
        .unwrap_err()
        .0;
    assert!(
        e.contains("/nonexistent/param.toml") && e.contains("no such file"),
        "{e}"
    );
    let dir = std::env::temp_dir().join(format!("spmhd_params_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("p.toml");
    std::fs::File::create(&f)
        .unwrap()
        .write_all(&[0xff, 0xfe, 0x00])
        .unwrap();
    let e = schema().resolve(Some(&f), &[]).unwrap_err().0;
    assert!(e.contains("not UTF-8"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
