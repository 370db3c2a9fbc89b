//! The documentation stays true to the engine: its generated parts match
//! what the engine generates now.

mod common;

use common::engine_ok;

fn repo_file(path: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_parameter_reference_in_the_docs_is_the_generated_one() {
    let generated = String::from_utf8(engine_ok(&["--print-params", "--markdown"]).stdout).unwrap();
    let page = repo_file("docs/parameters.md");
    let first = generated.lines().next().unwrap();
    let last = generated.lines().last().unwrap();
    let start = page
        .find(first)
        .expect("docs/parameters.md has the generated block's first marker");
    let end = page[start..].find(last).expect("and its last marker") + start + last.len() + 1;
    let in_docs = &page[start..end.min(page.len())];
    if in_docs != generated {
        let (n, (a, b)) = in_docs
            .lines()
            .zip(generated.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
            .unwrap_or((0, ("(lengths differ)", "")));
        panic!(
            "docs/parameters.md's reference is out of date (regenerate it with \
             `engine --print-params --markdown`); line {} of the block:\n  docs:   {a}\n  engine: {b}",
            n + 1
        );
    }
}
