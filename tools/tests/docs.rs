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

/// A fenced code block of a Markdown page, with the `<!-- test: … -->`
/// comments just above it that say how the test runs it.
struct Block {
    lang: String,
    body: String,
    rules: Vec<String>,
}

fn blocks(page: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut rules = Vec::new();
    let mut lines = page.lines();
    while let Some(line) = lines.next() {
        if let Some(rule) = line.strip_prefix("<!-- test: ") {
            rules.push(rule.trim_end_matches("-->").trim().to_string());
        } else if let Some(lang) = line.strip_prefix("```") {
            let body: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            out.push(Block {
                lang: lang.trim().to_string(),
                body: body.join("\n"),
                rules: std::mem::take(&mut rules),
            });
        } else if !line.trim().is_empty() {
            rules.clear();
        }
    }
    out
}

/// `"A" => "B"` (replace) or `"A" += "B"` (append B to lines starting with A).
fn rewrite(rules: &[String], line: &str) -> String {
    let mut line = line.to_string();
    for r in rules {
        let quoted: Vec<&str> = r.split('"').collect();
        if quoted.len() != 5 {
            continue;
        }
        let (a, op, b) = (quoted[1], quoted[2].trim(), quoted[3]);
        match op {
            "=>" => line = line.replace(a, b),
            "+=" if line.starts_with(a) => line = format!("{line} {b}"),
            "+=" => {}
            other => panic!("unknown test rule operator {other:?} in {r:?}"),
        }
    }
    line
}

/// The words after `prefix` in the rules that start with it.
fn rule_words(rules: &[String], prefix: &str) -> Vec<String> {
    rules
        .iter()
        .filter_map(|r| r.strip_prefix(prefix))
        .flat_map(|w| w.split_whitespace().map(String::from))
        .collect()
}

/// The commands of a shell block: continuation lines joined, comments cut,
/// `cargo run … --bin NAME --` as the built binary NAME; `cargo test` (what
/// CI itself runs) left out.
fn commands(body: &str) -> Vec<String> {
    let joined = body.replace("\\\n", " ");
    joined
        .lines()
        .map(|l| {
            let code = l.split(" # ").next().unwrap();
            code.split_whitespace().collect::<Vec<_>>().join(" ")
        })
        .filter(|l| !l.is_empty() && !l.starts_with("cargo test"))
        .map(|l| {
            if !l.starts_with("cargo") {
                return l;
            }
            let (head, args) = l.split_once(" -- ").expect("cargo run … -- ARGS");
            let bin = head
                .split_whitespace()
                .skip_while(|w| *w != "--bin")
                .nth(1)
                .unwrap_or_else(|| panic!("a cargo command the docs test does not know: {l}"));
            format!("{bin} {args}")
        })
        .collect()
}

/// Every Markdown page under `docs/` (its sub-folders too), sorted, as
/// repository paths.
fn doc_pages() -> Vec<String> {
    fn walk(dir: &std::path::Path, rel: &str, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()) {
            let name = e.file_name().to_string_lossy().to_string();
            let path = format!("{rel}/{name}");
            if e.file_type().unwrap().is_dir() {
                walk(&e.path(), &path, out);
            } else if name.ends_with(".md") {
                out.push(path);
            }
        }
    }
    let mut pages = Vec::new();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    walk(&root.join("docs"), "docs", &mut pages);
    pages.sort();
    pages
}

/// The targets of a page's Markdown links `](…)` and HTML `src="…"`, without
/// their `#anchor`.
fn link_targets(page: &str) -> Vec<String> {
    let md = page.split("](").skip(1).filter_map(|r| r.split(')').next());
    let html = page
        .split("src=\"")
        .skip(1)
        .filter_map(|r| r.split('"').next());
    md.chain(html)
        .map(|t| t.split('#').next().unwrap().trim().to_string())
        .filter(|t| !t.is_empty())
        .collect()
}

#[test]
fn every_link_of_the_readme_and_the_docs_stays_inside_the_repository_and_exists() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut pages = doc_pages();
    pages.push("README.md".into());
    let mut bad = Vec::new();
    for page in &pages {
        let text = repo_file(page);
        let dir = std::path::Path::new(page).parent().unwrap();
        for target in link_targets(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let path = root.join(dir).join(&target);
            let inside = path
                .canonicalize()
                .ok()
                .filter(|p| p.starts_with(root.canonicalize().unwrap()));
            if inside.is_none() {
                bad.push(format!("{page}: {target}"));
            }
        }
        if text.contains("../shared") {
            bad.push(format!("{page}: names ../shared"));
        }
    }
    assert!(
        bad.is_empty(),
        "links that lead nowhere or outside the repository:\n{}",
        bad.join("\n")
    );
}

#[test]
fn every_command_block_of_the_readme_and_the_docs_runs() {
    let dir = common::scratch("docs_commands");
    // The commands run from the repository's root in the docs: its docs/ (the
    // Athena++ reference data) is where they look for it.
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs");
    std::os::unix::fs::symlink(docs.canonicalize().unwrap(), dir.join("docs")).unwrap();
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_engine"))
        .parent()
        .unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // The docs first: the README's commands use what their examples write.
    let mut pages = doc_pages();
    pages.push("README.md".into());
    let python = common::python_can_import("numpy");
    let mut missing: Vec<String> = Vec::new();
    let mut ran = 0;
    for page in &pages {
        for b in blocks(&repo_file(page)) {
            if let Some(name) = b.rules.iter().find_map(|r| r.strip_prefix("file ")) {
                std::fs::write(dir.join(name), format!("{}\n", b.body)).unwrap();
                continue;
            }
            if b.lang == "python" && b.rules.iter().any(|r| r.starts_with("run")) {
                let writes: Vec<String> = rule_words(&b.rules, "run, writes ");
                // `run, needs A B` names the modules the block imports
                // beyond numpy (the spmhd package and its extras).
                let needs = rule_words(&b.rules, "run, needs ");
                if !python || !needs.iter().all(|m| common::python_can_import(m)) {
                    eprintln!(
                        "note: no python3 with numpy {}: {page}'s example not run",
                        needs.join(" ")
                    );
                    missing.extend(writes);
                    continue;
                }
                let o = std::process::Command::new("python3")
                    .args(["-c", &rewrite(&b.rules, &b.body)])
                    .current_dir(&dir)
                    .output()
                    .unwrap();
                assert!(
                    o.status.success(),
                    "{page}: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                continue;
            }
            if b.lang != "sh" {
                continue;
            }
            for cmd in commands(&b.body) {
                let cmd = rewrite(&b.rules, &cmd);
                if let Some(m) = missing.iter().find(|m| cmd.contains(m.as_str())) {
                    eprintln!("note: {cmd:?} needs {m}, which the skipped Python writes");
                    continue;
                }
                let began = std::time::Instant::now();
                let o = std::process::Command::new("bash")
                    .args(["-c", &cmd])
                    .current_dir(&dir)
                    .env("PATH", &path)
                    .env("SPMHD_GLASS_DIR", dir.join("glass"))
                    .output()
                    .unwrap();
                assert!(
                    o.status.success(),
                    "{page}: `{cmd}` failed: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                eprintln!("{page}: `{cmd}` ({:.1} s)", began.elapsed().as_secs_f64());
                ran += 1;
            }
        }
    }
    assert!(ran >= 15, "only {ran} commands found in the docs");
    std::fs::remove_dir_all(&dir).ok();
}
