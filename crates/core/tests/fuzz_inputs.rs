//! Mutation fuzzing of what sinew reads from files people download: the scene loader (RON parse,
//! validation and the program compiler it runs) and the glTF importer (document checks,
//! accessor reads, skeleton and clips). Each case takes a file of the corpus and applies a few
//! mutations — byte flips, deletions, duplications, and insertions of tokens from a dictionary of
//! RON and glTF syntax and hostile numbers — and the reader must return `Ok` or `Err`, never
//! panic (proptest catches the panic, shrinks the mutations and names the case).
//!
//! Why proptest and not cargo-fuzz: it runs on the stable toolchain inside `cargo test`, so CI
//! runs a bounded number of cases on every push from a fixed seed (reproducible; see
//! `common::config`), a failure shrinks to a short list of mutations, and the failing seed is
//! written to `fuzz_inputs.proptest-regressions` beside this file, to be committed: every crash
//! becomes a test replayed first on every later run. Coverage guidance is what it gives up; the
//! dictionary puts the syntax the parsers branch on within reach instead.
//!
//! The corpus is the repository's own files: every scene in `assets/scenes` and
//! `assets/deformed`, every file of the bad-scene suite, and the sample glTF files in
//! `tests/data/gltf`. `SINEW_FUZZ_CASES=N` runs N cases a target (default 200);
//! `SINEW_FRESH_SEEDS=1` draws fresh ones.

mod common;

use proptest::prelude::*;
use sinew_core::gltf::{ImportOptions, import_skin};
use sinew_core::scene::Scene;
use std::cell::Cell;
use std::path::{Path, PathBuf};

/// Tokens a mutation may insert: the syntax the parsers branch on and numbers that break
/// arithmetic.
const DICTIONARY: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "Some(",
    "None",
    "Group(brushes: [",
    "Brush(",
    "Skin(",
    "Twist(",
    "Kelvinlet(",
    "Ffd(",
    "1e39",
    "-1e38",
    "NaN",
    "inf",
    "-0",
    "0",
    "4294967295",
    "18446744073709551616",
    "1.8e19",
    "//",
    "/*",
    "\u{feff}",
    "\"node\":",
    "\"children\":[0]",
    "\"componentType\":5125",
    "\"count\":0",
    "999999",
    "\"sparse\":{}",
    "\"uri\":\"../x.bin\"",
    "\"path\":\"colour\"",
];

/// Numbers a mutation may put in place of one in the file: keeping the syntax valid, they reach
/// the validation, the compiler and the importers' arithmetic rather than the parser's errors.
const NUMBERS: &[&str] = &[
    "1e39",
    "-1e38",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "0",
    "1e-45",
    "-1",
    "1.8e19",
    "1e6",
    "1000001",
    "0.5",
    "4294967295",
    "65",
    "257",
    "100001",
    "3",
];

/// One mutation of a byte string; positions wrap around its length.
#[derive(Debug, Clone)]
enum Mutation {
    /// The `nth` number of the text (wrapping) replaced by `NUMBERS[value]`.
    Number {
        nth: u32,
        value: usize,
    },
    Flip {
        at: u32,
        byte: u8,
    },
    Insert {
        at: u32,
        token: usize,
    },
    Delete {
        at: u32,
        len: u8,
    },
    Duplicate {
        at: u32,
        len: u8,
        to: u32,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (any::<u32>(), 0..NUMBERS.len()).prop_map(|(nth, value)| Mutation::Number { nth, value }),
        1 => (any::<u32>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Flip { at, byte }),
        1 => (any::<u32>(), 0..DICTIONARY.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        1 => (any::<u32>(), any::<u8>()).prop_map(|(at, len)| Mutation::Delete { at, len }),
        1 => (any::<u32>(), any::<u8>(), any::<u32>())
            .prop_map(|(at, len, to)| Mutation::Duplicate { at, len, to }),
    ]
}

fn apply(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let n = bytes.len().max(1);
        match *m {
            Mutation::Number { nth, value } => {
                let numbers = number_spans(&bytes);
                if !numbers.is_empty() {
                    let (start, end) = numbers[nth as usize % numbers.len()];
                    bytes.splice(start..end, NUMBERS[value].bytes());
                }
            }
            Mutation::Flip { at, byte } => {
                if let Some(b) = bytes.get_mut(at as usize % n) {
                    *b = byte;
                }
            }
            Mutation::Insert { at, token } => {
                let at = (at as usize % n).min(bytes.len());
                bytes.splice(at..at, DICTIONARY[token].bytes());
            }
            Mutation::Delete { at, len } => {
                let at = (at as usize % n).min(bytes.len());
                let end = (at + len as usize).min(bytes.len());
                bytes.drain(at..end);
            }
            Mutation::Duplicate { at, len, to } => {
                let at = (at as usize % n).min(bytes.len());
                let end = (at + len as usize).min(bytes.len());
                let piece: Vec<u8> = bytes[at..end].to_vec();
                let to = (to as usize % n).min(bytes.len());
                bytes.splice(to..to, piece);
            }
        }
    }
    bytes
}

/// The byte ranges of the decimal numbers in `bytes` (digits, with a sign, point or exponent).
fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
            let start = if i > 0 && bytes[i - 1] == b'-' {
                i - 1
            } else {
                i
            };
            let mut end = i;
            while end < bytes.len() && matches!(bytes[end], b'0'..=b'9' | b'.' | b'e' | b'E' | b'-')
            {
                end += 1;
            }
            spans.push((start, end));
            i = end;
        } else {
            i += 1;
        }
    }
    spans
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

/// Every `.ron` file in the corpus folders.
fn scene_corpus() -> Vec<Vec<u8>> {
    let mut files = Vec::new();
    for folder in ["assets/scenes", "assets/deformed", "tests/bad_scenes"] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(repo(folder))
            .unwrap_or_else(|e| panic!("{folder}: {e}"))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "ron"))
            .collect();
        paths.sort();
        files.extend(paths.iter().map(|p| std::fs::read(p).unwrap()));
    }
    assert!(
        files.len() > 50,
        "the scene corpus has {} files",
        files.len()
    );
    files
}

/// A runner of `SINEW_FUZZ_CASES` cases (default 200) that records failures beside this file.
fn runner() -> proptest::test_runner::TestRunner {
    let mut config = common::config(cases());
    config.source_file = Some(file!());
    proptest::test_runner::TestRunner::new(config)
}

fn cases() -> u32 {
    std::env::var("SINEW_FUZZ_CASES")
        .ok()
        .map(|n| n.parse().expect("SINEW_FUZZ_CASES is a number"))
        .unwrap_or(200)
}

#[test]
fn mutated_scenes_load_or_fail_without_panicking() {
    let corpus = scene_corpus();
    let mut runner = runner();
    let strategy = (0..corpus.len(), prop::collection::vec(mutation(), 1..5));
    let (loaded, refused) = (Cell::new(0u32), Cell::new(0u32));
    runner
        .run(&strategy, |(file, mutations)| {
            let bytes = apply(corpus[file].clone(), &mutations);
            let text = String::from_utf8_lossy(&bytes);
            match Scene::from_ron(&text, "fuzzed.ron") {
                Ok(_) => loaded.set(loaded.get() + 1),
                Err(e) => {
                    refused.set(refused.get() + 1);
                    // Every refusal names the file.
                    prop_assert!(e.to_string().starts_with("fuzzed.ron"), "{e}");
                }
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!("scenes: {} loaded, {} refused", loaded.get(), refused.get());
    assert!(
        refused.get() > 0,
        "no mutation broke a scene: the harness mutates nothing"
    );
}

#[test]
fn mutated_gltf_files_import_or_fail_without_panicking() {
    let seeds: Vec<(&str, Vec<u8>)> = ["SimpleSkin.gltf", "Fox.glb"]
        .into_iter()
        .map(|name| {
            (
                name,
                std::fs::read(repo("tests/data/gltf").join(name)).unwrap(),
            )
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("sinew-fuzz-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut runner = runner();
    let strategy = (0..seeds.len(), prop::collection::vec(mutation(), 1..5));
    let (imported, refused) = (Cell::new(0u32), Cell::new(0u32));
    runner
        .run(&strategy, |(seed, mutations)| {
            let (name, bytes) = &seeds[seed];
            let path = dir.join(name);
            std::fs::write(&path, apply(bytes.clone(), &mutations)).unwrap();
            match import_skin(&path, &ImportOptions::default()) {
                Ok(_) => imported.set(imported.get() + 1),
                Err(_) => refused.set(refused.get() + 1),
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "glTF: {} imported, {} refused",
        imported.get(),
        refused.get()
    );
    assert!(
        refused.get() > 0,
        "no mutation broke a glTF file: the harness mutates nothing"
    );
}
