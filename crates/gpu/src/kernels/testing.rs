//! Helpers of the kernels' GPU-free tests: identifier search in WGSL text and struct layouts by
//! naga, compared with the Rust structs the host uploads.

/// Whether `word` occurs in `text` as a whole identifier.
pub fn has_identifier(text: &str, word: &str) -> bool {
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(word).any(|(at, _)| {
        let before = text[..at].chars().next_back();
        let after = text[at + word.len()..].chars().next();
        !before.is_some_and(is_ident) && !after.is_some_and(is_ident)
    })
}

/// Size and member offsets of the WGSL struct `name`, by naga's layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .expect("naga lays out the module");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, ty)| ty.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("the kernel declares no struct {name}"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let members = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (layouter[handle].size, members)
}

/// A Rust struct's WGSL name, size and member offsets.
pub type RustLayout = (&'static str, usize, Vec<(&'static str, usize)>);

/// Asserts that every Rust struct in `cases` has the size and member offsets of the WGSL struct
/// of the same name in `module`.
pub fn assert_layouts_match(module: &naga::Module, cases: Vec<RustLayout>) {
    for (name, rust_size, rust_members) in cases {
        let (wgsl_size, wgsl_members) = wgsl_layout(module, name);
        assert_eq!(wgsl_size as usize, rust_size, "size of {name}");
        let rust_members: Vec<(String, u32)> = rust_members
            .into_iter()
            .map(|(n, o)| (n.to_string(), o as u32))
            .collect();
        assert_eq!(wgsl_members, rust_members, "members of {name}");
    }
}
