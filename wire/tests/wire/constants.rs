//! `docs/protocol.md`'s constants table (`quad_wire::protocol::constants`: names, values and
//! types, each listed once) and its algorithm codes (`quad_wire::Algorithm::ALL`).

use crate::markdown::{assert_agrees, doc, table_under};
use quad_wire::Algorithm;
use quad_wire::protocol::constants;
use std::collections::BTreeMap;

#[test]
fn the_algorithm_codes_are_the_codes_of_the_code() {
    let doc = doc();
    let t = match table_under(&doc, "### Algorithm codes", &["code", "name", "algorithm"]) {
        Ok(t) => t,
        Err(e) => return assert_agrees("algorithm codes", &[e]),
    };
    let documented: BTreeMap<String, String> = t
        .rows
        .iter()
        .map(|r| (r[0].clone(), r[1].clone()))
        .collect();
    let code: BTreeMap<String, String> = Algorithm::ALL
        .iter()
        .map(|a| (a.code().to_string(), a.name().to_string()))
        .collect();
    let mut errors = Vec::new();
    if documented != code {
        errors.push(format!(
            "algorithm codes: the doc lists (code, name) {documented:?}, quad_wire::Algorithm::ALL has {code:?}"
        ));
    }
    if t.rows.len() != documented.len() {
        errors.push("algorithm codes: a code is listed twice".to_string());
    }
    assert_agrees("algorithm codes", &errors);
}

#[test]
fn the_constants_table_has_the_values_of_the_code() {
    let code = constants();
    let doc = doc();
    let columns = ["constant", "value", "type", "meaning"];
    let t = match table_under(&doc, "### Constants", &columns) {
        Ok(t) => t,
        Err(e) => return assert_agrees("constants", &[e]),
    };
    let mut errors = Vec::new();
    for row in &t.rows {
        let name = row[0].as_str();
        let Some(c) = code.iter().find(|c| c.name == name) else {
            errors.push(format!(
                "constant {name}: in the doc, not among quad_wire::protocol::constants"
            ));
            continue;
        };
        match row[1].parse::<u64>() {
            Ok(v) if v == c.value => {}
            Ok(v) => errors.push(format!(
                "constant {name}: value in the doc {v}, in the code {}",
                c.value
            )),
            Err(_) => errors.push(format!(
                "constant {name}: value `{}` is not a decimal number (the code has {})",
                row[1], c.value
            )),
        }
        if row[2] != c.ty {
            errors.push(format!(
                "constant {name}: type in the doc `{}`, in the code `{}`",
                row[2], c.ty
            ));
        }
    }
    for c in &code {
        let n = t.rows.iter().filter(|r| r[0] == c.name).count();
        if n != 1 {
            errors.push(format!(
                "constant {} (= {}): listed {n} times in the doc, expected once",
                c.name, c.value
            ));
        }
    }
    assert_agrees("constants", &errors);
}
