//! `--help` as a user reads it (issue 24): every subcommand, nested ones too, walked from
//! `hexcal --help`'s list; every command listed and every flag and argument has its text,
//! and no page that accepts `--model` says "42", since the parameters are then whatever
//! `--model` names.

use crate::common::cli::{Sandbox, assert_success, text};

/// One entry of a help page's Options, Arguments or Commands section.
struct Entry {
    section: String,
    line: String,
    has_text: bool,
}

/// The help page of `hexcal PATH… --help`.
fn help(s: &Sandbox, path: &[String]) -> String {
    let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
    args.push("--help");
    let out = s.run(&args);
    assert_success(&out);
    text(&out.stdout)
}

/// Whether `rest`, what follows a flag on its line or the line under it, is a description
/// and not only what clap adds to any flag (its default or its possible values).
fn is_description(rest: &str) -> bool {
    let rest = rest.trim();
    !rest.is_empty()
        && !rest.starts_with("[default:")
        && !rest.starts_with("[possible values:")
        && !rest.starts_with("Possible values:")
}

/// The entries of a page: clap's short form puts the text on the flag's line after two
/// spaces or more, its long form (once any flag has a long text) on the lines under it,
/// indented deeper.
fn entries(page: &str) -> Vec<Entry> {
    let lines: Vec<&str> = page.lines().collect();
    let mut section = String::new();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if !line.starts_with(' ') && line.ends_with(':') {
            section = line.trim_end_matches(':').to_string();
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        let body = line.trim();
        let entry = match section.as_str() {
            "Options" | "Arguments" => {
                indent > 0 && indent <= 6 && body.starts_with(['-', '<', '['])
            }
            "Commands" => indent > 0 && indent <= 2 && !body.is_empty(),
            _ => false,
        };
        if !entry {
            continue;
        }
        let same_line = body.split_once("  ").map(|(_, r)| r);
        let has_text = match section.as_str() {
            "Commands" => body.split_whitespace().nth(1).is_some(),
            _ => {
                same_line.is_some_and(is_description)
                    || lines.get(i + 1).is_some_and(|next| {
                        let deeper = next.len() - next.trim_start().len() > indent;
                        deeper && !next.trim_start().starts_with('-') && is_description(next)
                    })
            }
        };
        found.push(Entry {
            section: section.clone(),
            line: body.to_string(),
            has_text,
        });
    }
    found
}

/// `hexcal`'s pages, the root's first, each with its path of subcommands.
fn every_page(s: &Sandbox) -> Vec<(Vec<String>, String)> {
    let mut pages = Vec::new();
    let mut todo: Vec<Vec<String>> = vec![Vec::new()];
    while let Some(path) = todo.pop() {
        let page = help(s, &path);
        for e in entries(&page).iter().filter(|e| e.section == "Commands") {
            let Some(name) = e.line.split_whitespace().next() else {
                continue;
            };
            if name != "help" {
                let mut sub = path.clone();
                sub.push(name.to_string());
                todo.push(sub);
            }
        }
        pages.push((path, page));
    }
    pages
}

#[test]
fn every_command_and_flag_has_its_help_and_none_counts_42_where_the_model_is_chosen() {
    let s = Sandbox::new();
    let pages = every_page(&s);
    let names: Vec<String> = pages.iter().map(|(p, _)| p.join(" ")).collect();
    for sub in [
        "identify",
        "measure",
        "plan",
        "table",
        "report",
        "deploy linuxcnc",
    ] {
        assert!(
            names.iter().any(|n| n == sub),
            "{sub} not walked: {names:?}"
        );
    }
    let mut missing = Vec::new();
    let mut forty_two = Vec::new();
    for (path, page) in &pages {
        let name = format!("hexcal {}", path.join(" "));
        for e in entries(page).iter().filter(|e| !e.has_text) {
            missing.push(format!("{name}: {} {:?}", e.section, e.line));
        }
        if page.contains("--model") {
            for line in page.lines().filter(|l| {
                l.split(|c: char| !c.is_ascii_digit())
                    .any(|number| number == "42")
            }) {
                forty_two.push(format!("{name}: {}", line.trim()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "entries without help text:\n{}",
        missing.join("\n")
    );
    assert!(
        forty_two.is_empty(),
        "'42' where --model chooses the parameters:\n{}",
        forty_two.join("\n")
    );
    // The summaries show more than µm and mrad (ppm for a leg scale, mm, degrees).
    assert!(!pages[0].1.contains("summaries show µm and mrad"));
}

/// The parser itself, on pages of both of clap's forms.
#[test]
fn an_entry_without_text_is_found_in_either_form() {
    let short = "Options:\n      --x <X>  Grid along x\n      --y <Y>\n  -h, --help  Print help\n";
    let found: Vec<(String, bool)> = entries(short)
        .into_iter()
        .map(|e| (e.line, e.has_text))
        .collect();
    assert_eq!(
        found,
        [
            ("--x <X>  Grid along x".to_string(), true),
            ("--y <Y>".to_string(), false),
            ("-h, --help  Print help".to_string(), true)
        ]
    );
    let long = "Commands:\n  identify  Identify\n  measure\n\nOptions:\n      --method <METHOD>\n          Possible values:\n          - fk-loop: the loop\n\n      --model <PARTS>\n          Model parts\n\n          [default: joints]\n";
    let found: Vec<(String, bool)> = entries(long)
        .into_iter()
        .map(|e| (e.line, e.has_text))
        .collect();
    assert_eq!(
        found,
        [
            ("identify  Identify".to_string(), true),
            ("measure".to_string(), false),
            ("--method <METHOD>".to_string(), false),
            ("--model <PARTS>".to_string(), true)
        ]
    );
}
