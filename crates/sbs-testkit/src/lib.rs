//! Test support shared by the steer-by-switch crates; a dev-dependency only.
//!
//! [`line_mutations`] turns a valid input file (vehicle, scenario, netlist: TOML,
//! one `key = value` per line) into many slightly broken ones, for the tests that
//! hold the project to "bad input gets a located error, never a panic".

/// Which single-line mutations [`line_mutations`] makes of each line.
#[derive(Clone, Copy, Debug, Default)]
pub struct Mutations<'a> {
    /// The line removed.
    pub drop_line: bool,
    /// The line written twice (a duplicate key or table).
    pub duplicate_line: bool,
    /// The value of a `key = value` line replaced by each of these (the text after
    /// the key, e.g. `"= -1"`; with [`Self::numeric_values_only`] the text after
    /// `key = `).
    pub replacements: &'a [&'a str],
    /// Replace values only where the line reads `key = <number>` (split at " = ").
    pub numeric_values_only: bool,
    /// The key of a `key = value` line misspelt (its first `_` removed; lines
    /// without one are left out).
    pub garble_key: bool,
}

/// Every mutation of `text` that [`Mutations`] asks for, each changing one line,
/// in line order. The lines are joined with `\n` (no trailing newline).
pub fn line_mutations(text: &str, m: &Mutations) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let with_line = |i: usize, line: &str| {
        let mut v = lines.clone();
        v[i] = line;
        v.join("\n")
    };
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if m.drop_line {
            let mut v = lines.clone();
            v.remove(i);
            out.push(v.join("\n"));
        }
        if m.duplicate_line {
            let mut v = lines.clone();
            v.insert(i, line);
            out.push(v.join("\n"));
        }
        if m.numeric_values_only {
            if let Some((key, value)) = line.split_once(" = ") {
                if value.parse::<f64>().is_ok() {
                    for r in m.replacements {
                        out.push(with_line(i, &format!("{key} = {r}")));
                    }
                }
            }
        } else if let Some((key, _)) = line.split_once('=') {
            for r in m.replacements {
                out.push(with_line(i, &format!("{key}{r}")));
            }
        }
        if m.garble_key && line.contains('=') {
            let garbled = line.replacen('_', "", 1);
            // A key without `_` has nothing to garble (no no-op "mutation").
            if garbled != *line {
                out.push(with_line(i, &garbled));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[a]\nx_m = 1.5\nname = \"n\"";

    #[test]
    fn each_mutation_changes_one_line() {
        let m = Mutations {
            drop_line: true,
            duplicate_line: true,
            replacements: &["= -1", "= true"],
            garble_key: true,
            ..Mutations::default()
        };
        let v = line_mutations(TEXT, &m);
        // 3 lines dropped, 3 doubled, 2 × 2 replacements, 1 garbled key (`name`
        // has no `_` to remove).
        assert_eq!(v.len(), 3 + 3 + 4 + 1, "{v:#?}");
        assert!(v.contains(&"x_m = 1.5\nname = \"n\"".to_string()));
        assert!(v.contains(&"[a]\nx_m = 1.5\nx_m = 1.5\nname = \"n\"".to_string()));
        assert!(v.contains(&"[a]\nx_m = -1\nname = \"n\"".to_string()));
        assert!(v.contains(&"[a]\nxm = 1.5\nname = \"n\"".to_string()));
        assert!(v.iter().all(|t| t != TEXT));
    }

    #[test]
    fn numeric_only_replaces_numbers_alone() {
        let m = Mutations {
            replacements: &["nan"],
            numeric_values_only: true,
            ..Mutations::default()
        };
        assert_eq!(
            line_mutations(TEXT, &m),
            vec!["[a]\nx_m = nan\nname = \"n\"".to_string()]
        );
    }
}
