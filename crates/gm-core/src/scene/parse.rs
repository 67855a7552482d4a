//! Reading scene text: TOML into a [`SceneSpec`], with errors that name the
//! line, column, table and key, the nearest valid key for a misspelt one, and
//! `--set KEY=VALUE` overrides applied to the parsed table.

use super::spec::SceneSpec;
use crate::error::SceneError;

/// Parses scene TOML `text` into its specification, applying `overrides`
/// (dotted keys such as `friction.environment`, array elements as
/// `state.1.slide` or by name as `state.pivot.slide`; values in TOML syntax)
/// in order.
pub fn parse_spec(text: &str, overrides: &[(String, String)]) -> Result<SceneSpec, SceneError> {
    if let Some(e) = control_character(text) {
        return Err(e);
    }
    if overrides.is_empty() {
        return toml::from_str(text).map_err(|e| toml_error(text, &e));
    }
    let mut table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
    for (key, value) in overrides {
        apply_override(&mut table, key, value)?;
    }
    toml::Value::Table(table.clone())
        .try_into()
        .map_err(|_: toml::de::Error| override_error(&table, overrides))
}

/// Names the field an override broke: the table is written out again and
/// read with positions, so the error can name its table and key; when that
/// field is one an override set, the override is named too.
fn override_error(table: &toml::Table, overrides: &[(String, String)]) -> SceneError {
    let text = toml::to_string(table).unwrap_or_default();
    let mut err = match toml::from_str::<SceneSpec>(&text) {
        Err(e) => toml_error(&text, &e),
        Ok(_) => SceneError::new("", "the overridden scene cannot be read"),
    };
    // Positions in the rewritten text mean nothing to the user.
    err.location = None;
    let dotted = |f: &str| f.replace('[', ".").replace(']', "");
    let field = dotted(&err.field);
    let culprit = overrides.iter().rev().find(|(k, _)| {
        let k = dotted(k);
        !field.is_empty()
            && (field == k
                || field.starts_with(&format!("{k}."))
                || k.starts_with(&format!("{field}.")))
    });
    if let Some((key, value)) = culprit {
        if err.field.is_empty() {
            err.field = key.clone();
        }
        err.reason = format!("{} (set by --set {key}={value})", err.reason);
    } else {
        err.reason = format!("{} (after --set overrides)", err.reason);
    }
    err
}

/// Sets `key` (dotted path; numeric segments index arrays) to the TOML `value`.
fn apply_override(table: &mut toml::Table, key: &str, value: &str) -> Result<(), SceneError> {
    // One override sets one key to one value: a line break, a comment or
    // text after the value would let it say more than it seems to.
    if let Some(c) = value.chars().find(|c| matches!(c, '\n' | '\r')) {
        return Err(SceneError::new(
            key,
            format!(
                "`{}` holds a line break ({}): one --set sets one key to one value",
                value.escape_debug(),
                c.escape_debug()
            ),
        ));
    }
    if let Some(c) = value.chars().find(|&c| c.is_control() && c != '\t') {
        return Err(SceneError::new(
            key,
            format!(
                "`{}` holds {}: a value is TOML text, which allows no control character",
                value.escape_debug(),
                if c == '\0' {
                    "a NUL byte (U+0000)".to_string()
                } else {
                    format!("a control character (U+{:04X})", u32::from(c))
                }
            ),
        ));
    }
    let parts: Vec<&str> = key.split('.').collect();
    if let Some(bad) = parts.iter().find(|p| {
        p.is_empty()
            || p.chars()
                .any(|c| c.is_whitespace() || c.is_control() || c == '#')
    }) {
        return Err(SceneError::new(
            key.escape_debug().to_string(),
            format!(
                "`{}` is not a key part: a key is names or indices joined by `.`, without spaces, e.g. `friction.environment` or `state.0.slide`",
                bad.escape_debug()
            ),
        ));
    }
    let parsed: toml::Value = value.parse().map_err(|e: toml::de::Error| {
        SceneError::new(
            key,
            format!(
                "`{}` is not one TOML value (nothing may follow it, not even a comment): {}",
                value.escape_debug(),
                e.message().trim()
            ),
        )
    })?;
    // A table replaced by a plain value: name its keys, which are what to set.
    if let Some(toml::Value::Table(old)) = get_path(table, &parts)
        && !parsed.is_table()
    {
        let keys: Vec<String> = old.keys().map(|k| format!("`{k}`")).collect();
        let example = old.keys().next().map_or(String::new(), |k| {
            format!(", e.g. `--set {key}.{k}={value}`")
        });
        return Err(SceneError::new(
            key,
            format!(
                "`{key}` is a table (with {}), not a value: set one of its keys{example}",
                keys.join(", ")
            ),
        ));
    }
    let mut root = toml::Value::Table(std::mem::take(table));
    let done = set_path(&mut root, &parts, parsed);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    if done {
        Ok(())
    } else {
        Err(SceneError::new(
            key,
            "no such place in the scene to override",
        ))
    }
}

/// The value at `path` below `table` (array elements by index or by `name`).
fn get_path<'a>(table: &'a toml::Table, path: &[&str]) -> Option<&'a toml::Value> {
    let (head, rest) = path.split_first()?;
    let mut node = table.get(*head)?;
    for part in rest {
        node = match node {
            toml::Value::Table(t) => t.get(*part)?,
            toml::Value::Array(a) => match part.parse::<usize>() {
                Ok(i) => a.get(i)?,
                Err(_) => a.iter().find(|n| {
                    n.get("name")
                        .and_then(toml::Value::as_str)
                        .is_some_and(|name| name == *part)
                })?,
            },
            _ => return None,
        };
    }
    Some(node)
}

/// Sets the value at `path` below `node`; a missing last key of a table is added.
fn set_path(node: &mut toml::Value, path: &[&str], value: toml::Value) -> bool {
    let Some((head, rest)) = path.split_first() else {
        *node = value;
        return true;
    };
    match node {
        toml::Value::Table(t) if rest.is_empty() => {
            t.insert(head.to_string(), value);
            true
        }
        toml::Value::Table(t) => t.get_mut(*head).is_some_and(|n| set_path(n, rest, value)),
        // An array element by index, or a table in it by its `name` (states).
        toml::Value::Array(a) => match head.parse::<usize>() {
            Ok(i) => a.get_mut(i),
            Err(_) => a.iter_mut().find(|n| {
                n.get("name")
                    .and_then(toml::Value::as_str)
                    .is_some_and(|name| name == *head)
            }),
        }
        .is_some_and(|n| set_path(n, rest, value)),
        _ => false,
    }
}

/// A control character other than tab and line breaks, which TOML allows
/// nowhere (not in strings or comments either): named as such, at its line
/// and column and in its table and key, where the parser would report what
/// it expected instead (a NUL after a number reads "invalid float").
fn control_character(text: &str) -> Option<SceneError> {
    let (start, c) = text
        .char_indices()
        .find(|&(_, c)| (c <= '\u{1f}' || c == '\u{7f}') && !matches!(c, '\t' | '\n' | '\r'))?;
    let what = if c == '\0' {
        "a NUL byte (U+0000)".to_string()
    } else {
        format!("a control character (U+{:04X})", u32::from(c))
    };
    let mut err = SceneError::new(
        field_at(text, start),
        format!(
            "{what}: a scene file is text, and TOML allows no control character but tab and line breaks; remove it"
        ),
    );
    err.location = Some(location(text, start));
    Some(err)
}

/// Line and column (1-based, in characters) of byte `start` of `text`.
fn location(text: &str, start: usize) -> (usize, usize) {
    let before = &text[..start.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The dotted field at byte `start` of `text`: the enclosing table (e.g.
/// `fingers` or the third `[[state]]` as `state[2]`) and, when `start` is in
/// a value, the key on its line.
fn field_at(text: &str, start: usize) -> String {
    let start = start.min(text.len());
    let mut table = String::new();
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    let line_end = text[start..].find('\n').map_or(text.len(), |k| start + k);
    for l in text[..line_end].lines() {
        let l = l.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let n = counts.entry(name.trim().to_string()).or_default();
            table = format!("{}[{}]", name.trim(), *n);
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = name.trim().to_string();
        }
    }
    let mut path = vec![table];
    let line = text[..start].rsplit('\n').next().unwrap_or("");
    if let Some((key, _)) = line.rsplit_once('=') {
        let key = key.trim().rsplit([',', '{']).next().unwrap_or("").trim();
        if !key.is_empty() && !key.starts_with('[') {
            path.push(key.to_string());
        }
    }
    path.retain(|p| !p.is_empty());
    path.join(".")
}

/// Turns a TOML error into a [`SceneError`] with line, column and the table it is in.
fn toml_error(text: &str, e: &toml::de::Error) -> SceneError {
    let mut err = SceneError::new("", suggest_key(e.message().trim()));
    let mut path: Vec<String> = Vec::new();
    if let Some(span) = e.span() {
        err.location = Some(location(text, span.start));
        // Name the key on the line the error points at (when it points at a
        // value).
        path.push(field_at(text, span.start));
    }
    // For "missing field `x`", the field itself.
    if let Some(name) = e
        .message()
        .strip_prefix("missing field `")
        .and_then(|r| r.split('`').next())
    {
        path.push(name.to_string());
    }
    path.retain(|p| !p.is_empty());
    err.field = path.join(".");
    err
}

/// Adds the nearest valid key to serde's "unknown field `x`, expected one of
/// `a`, `b`" message.
fn suggest_key(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some((key, expected)) = rest.split_once('`') else {
        return message.to_string();
    };
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    let nearest = candidates.iter().min_by_key(|c| edit_distance(key, c));
    match nearest {
        Some(n) if edit_distance(key, n) <= key.len().max(2) / 2 + 1 => {
            format!(
                "unknown key `{key}` (did you mean `{n}`?); valid keys: {}",
                candidates.join(", ")
            )
        }
        _ => format!("unknown key `{key}`; valid keys: {}", candidates.join(", ")),
    }
}

/// Levenshtein distance, for key suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (prev + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}
