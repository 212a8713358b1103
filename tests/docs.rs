//! The documentation points at things that exist: every relative link in `README.md`,
//! `CHANGELOG.md` and the Markdown under `docs/guide/` and `docs/results/` resolves from the file
//! that holds it, and every scenario or curriculum those files name exists and loads.

use std::path::{Path, PathBuf};

use soccer_engine::config::ConfigFile;

use crate::util::display;

/// The documentation files checked, relative to the repository root, sorted.
fn doc_files() -> Vec<PathBuf> {
    let mut out = vec![PathBuf::from("README.md"), PathBuf::from("CHANGELOG.md")];
    for dir in ["docs/guide", "docs/results"] {
        let mut stack = vec![PathBuf::from(dir)];
        while let Some(d) = stack.pop() {
            let entries =
                std::fs::read_dir(&d).unwrap_or_else(|e| panic!("read {}: {e}", d.display()));
            for entry in entries {
                let p = entry.expect("dir entry").path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "md") {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

/// `text` with the contents of fenced code blocks and inline code spans blanked out (newlines
/// kept, so offsets still give the same line numbers): a `](` inside code is not a link.
fn without_code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut in_fence = false;
    for line in text.split_inclusive('\n') {
        let fence = line.trim_start().starts_with("```");
        if in_fence || fence {
            if fence {
                in_fence = !in_fence;
            }
            out.extend(line.chars().map(|c| if c == '\n' { '\n' } else { ' ' }));
        } else {
            out.push_str(line);
        }
    }
    // Inline code spans: a run of n backticks up to the next run of exactly n backticks, which
    // may lie on a later line; an unclosed run stays as it is.
    let chars: Vec<char> = out.chars().collect();
    let mut blanked = chars.clone();
    let run_at = |i: usize| chars[i..].iter().take_while(|&&c| c == '`').count();
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            i += 1;
            continue;
        }
        let n = run_at(i);
        let mut j = i + n;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let m = run_at(j);
                if m == n {
                    close = Some(j);
                    break;
                }
                j += m;
            } else {
                j += 1;
            }
        }
        match close {
            Some(j) => {
                for c in &mut blanked[i..j + n] {
                    if *c != '\n' {
                        *c = ' ';
                    }
                }
                i = j + n;
            }
            None => i += n,
        }
    }
    blanked.into_iter().collect()
}

/// The relative link targets of inline links `[text](target)` and images `![alt](target)` in a
/// Markdown text, outside code, with the 1-based line each sits on: the target without its
/// `#anchor` or title. Web and mail links (`http:`, `https:`, `mailto:`) and links to an anchor
/// of the same page are left out.
pub fn relative_links(markdown: &str) -> Vec<(usize, String)> {
    let text = without_code(markdown);
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = text[from..].find("](") {
        let start = from + k + 2;
        from = start;
        // The target runs to the `)` that closes the link; a title after a space is dropped.
        let mut depth = 0usize;
        let mut end = None;
        for (o, c) in text[start..].char_indices() {
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => {
                    end = Some(start + o);
                    break;
                }
                ')' => depth -= 1,
                '\n' => break,
                _ => {}
            }
        }
        let Some(end) = end else { continue };
        let inner = text[start..end].trim();
        let target = inner
            .strip_prefix('<')
            .and_then(|t| t.split_once('>').map(|(t, _)| t))
            .unwrap_or_else(|| inner.split_whitespace().next().unwrap_or(""));
        let lower = target.to_ascii_lowercase();
        if ["http://", "https://", "mailto:"]
            .iter()
            .any(|p| lower.starts_with(p))
        {
            continue;
        }
        let path = target.split('#').next().unwrap_or("");
        if path.is_empty() {
            continue;
        }
        let line = 1 + text[..start].matches('\n').count();
        out.push((line, path.to_string()));
    }
    out
}

/// Every scenario or curriculum file a text names: each token `scenarios/....ron` or
/// `curricula/....ron` (letters, digits, `_`, `/`, `.`, `-`), with the 1-based line it sits on.
/// A token is a repository path when, with any leading `./` or `../` removed, the whole path
/// starts with `scenarios/` or `curricula/` (`../scenarios/near_ball.ron` in a curriculum excerpt
/// is `scenarios/near_ball.ron`); a longer path that merely holds such a folder
/// (`tests/fixtures/scenarios/x.ron`) is not one. Code is included: commands name files too.
pub fn named_config_files(text: &str) -> Vec<(usize, String)> {
    let is_path_char = |c: char| c.is_ascii_alphanumeric() || "_/.-".contains(c);
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(k) = rest.find(|c: char| is_path_char(c)) {
            let tail = &rest[k..];
            let len = tail.find(|c: char| !is_path_char(c)).unwrap_or(tail.len());
            let token = &tail[..len];
            rest = &tail[len..];
            let mut path = token;
            loop {
                if let Some(p) = path.strip_prefix("./") {
                    path = p;
                } else if let Some(p) = path.strip_prefix("../") {
                    path = p;
                } else {
                    break;
                }
            }
            if !(path.starts_with("scenarios/") || path.starts_with("curricula/")) {
                continue;
            }
            // The longest piece ending in `.ron` (a sentence's full stop is not part of it).
            if let Some(end) = path.rfind(".ron") {
                let name = &path[..end + 4];
                if name.len() > "scenarios/".len() + 4 {
                    out.push((n + 1, name.to_string()));
                }
            }
        }
    }
    out
}

#[test]
fn link_extraction_finds_links_and_images_and_skips_web_links_anchors_and_code() {
    let text = "See [the guide](docs/guide/README.md#top) and ![a plot](../walk_prior/plots/x.png).\n\
                A [web page](https://example.org/a.md), [mail](mailto:a@b.c), [here](#local).\n\
                `not [a link](in/code.md)` and\n\
                ```\n[nor](in/a/fence.md)\n```\n\
                [a bogus link](docs/no_such_file.md \"a title\")\n\
                [wrapped `code`\n text](docs/results/README.md)\n";
    assert_eq!(
        relative_links(text),
        [
            (1, "docs/guide/README.md".to_string()),
            (1, "../walk_prior/plots/x.png".to_string()),
            (7, "docs/no_such_file.md".to_string()),
            (9, "docs/results/README.md".to_string()),
        ]
    );
}

#[test]
fn a_bogus_link_is_reported_with_its_file_and_line() {
    let text = "Fine: [README](README.md).\nBroken: [nothing](docs/guide/no_such_page.md).\n";
    let bad = broken_links(Path::new("README.md"), text);
    assert_eq!(
        bad,
        ["README.md:2: `docs/guide/no_such_page.md` does not exist"]
    );
}

#[test]
fn named_file_extraction_reads_repository_paths_only() {
    let text = "engine eval scenarios/eval_200.ron --baseline; scenario: \"../scenarios/near_ball.ron\"\n\
                the folder scenarios/walk_prior/ and curricula/quickstart.ron.\n\
                tests/fixtures/invalid/scenarios/x.ron and docs/scenarios/y.ron are not named\n\
                `curricula/no_such_curriculum.ron`:7:3\n";
    assert_eq!(
        named_config_files(text),
        [
            (1, "scenarios/eval_200.ron".to_string()),
            (1, "scenarios/near_ball.ron".to_string()),
            (2, "curricula/quickstart.ron".to_string()),
            (4, "curricula/no_such_curriculum.ron".to_string()),
        ]
    );
    let bad = bad_config_files(Path::new("README.md"), text);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].starts_with("README.md:4: `curricula/no_such_curriculum.ron` does not load: "),
        "{}",
        bad[0]
    );
}

/// The links of `text` (the contents of `doc`) whose target does not exist, as
/// `doc:line: message`.
fn broken_links(doc: &Path, text: &str) -> Vec<String> {
    let folder = doc.parent().unwrap_or(Path::new(""));
    relative_links(text)
        .into_iter()
        .filter(|(_, target)| {
            let resolved = if target.starts_with('/') {
                PathBuf::from(target.trim_start_matches('/'))
            } else {
                folder.join(target)
            };
            !resolved.exists()
        })
        .map(|(line, target)| format!("{}:{line}: `{target}` does not exist", display(doc)))
        .collect()
}

/// The scenario and curriculum files `text` (the contents of `doc`) names that do not exist or
/// do not load, as `doc:line: message`.
fn bad_config_files(doc: &Path, text: &str) -> Vec<String> {
    named_config_files(text)
        .into_iter()
        .filter_map(|(line, name)| {
            ConfigFile::load(Path::new(&name))
                .err()
                .map(|e| format!("{}:{line}: `{name}` does not load: {e}", display(doc)))
        })
        .collect()
}

#[test]
fn every_relative_link_in_the_documentation_resolves() {
    let mut bad = Vec::new();
    let mut links = 0;
    for doc in doc_files() {
        let text =
            std::fs::read_to_string(&doc).unwrap_or_else(|e| panic!("read {}: {e}", display(&doc)));
        links += relative_links(&text).len();
        bad.extend(broken_links(&doc, &text));
    }
    assert!(
        links > 50,
        "only {links} relative links found: is the extraction broken?"
    );
    assert!(bad.is_empty(), "broken links:\n{}", bad.join("\n"));
}

#[test]
fn every_scenario_and_curriculum_the_documentation_names_loads() {
    let mut bad = Vec::new();
    let mut named = 0;
    for doc in doc_files() {
        let text =
            std::fs::read_to_string(&doc).unwrap_or_else(|e| panic!("read {}: {e}", display(&doc)));
        named += named_config_files(&text).len();
        bad.extend(bad_config_files(&doc, &text));
    }
    assert!(
        named > 20,
        "only {named} named files found: is the extraction broken?"
    );
    assert!(
        bad.is_empty(),
        "files the documentation names that do not load:\n{}",
        bad.join("\n")
    );
}
