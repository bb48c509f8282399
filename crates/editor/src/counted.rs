//! Counts as a person writes them: "1 joint", "2 joints", "0 clips".

/// `n` and its noun: `one` when `n` is 1, `many` otherwise (`counted(1, "brush", "brushes")`).
pub(crate) fn counted<N: std::fmt::Display + PartialEq + From<u8>>(
    n: N,
    one: &str,
    many: &str,
) -> String {
    let noun = if n == N::from(1) { one } else { many };
    format!("{n} {noun}")
}

#[cfg(test)]
mod tests {
    use super::counted;

    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(counted(1u32, "warning", "warnings"), "1 warning");
        assert_eq!(counted(0u32, "clip", "clips"), "0 clips");
        assert_eq!(counted(24u32, "joint", "joints"), "24 joints");
        assert_eq!(counted(2u64, "brush", "brushes"), "2 brushes");
    }
}
