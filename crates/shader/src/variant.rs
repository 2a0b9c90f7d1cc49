//! Variant keys and enumeration of declared and used variants.

use std::collections::BTreeSet;

use crate::asset::PassDesc;

/// Defines the shader compiler sets itself (see `ShaderCompiler::compile`); a shader may test them
/// with `#ifdef` but must not declare them as keywords or defines.
pub const RESERVED_DEFINES: &[&str] = &["REVERSED_Z", "MAIN_LIGHT_SHADOWS_ANY"];

/// The most variants one pass may declare. `penumbra check` and graph checks compile every
/// declared variant (tens of milliseconds each, so 4096 take minutes), and enumerating them holds
/// every key in memory; a pass over the limit is refused before anything enumerates it. Unity
/// strips variants per build for the same reason; here a shader states only what it uses.
pub const MAX_VARIANTS_PER_PASS: u64 = 4096;

/// `Err(message)` when `pass` declares more than [`MAX_VARIANTS_PER_PASS`] variants; the message
/// gives the count, the set sizes that multiply to it and the fix.
pub fn check_variant_count(pass: &PassDesc) -> Result<(), String> {
    let count = pass.declared_variant_count();
    if count <= MAX_VARIANTS_PER_PASS {
        return Ok(());
    }
    let sizes: Vec<String> = pass
        .keyword_sets()
        .iter()
        .map(|s| s.len().to_string())
        .collect();
    let count = if count == u64::MAX {
        "more than 18446744073709551615".to_string()
    } else {
        count.to_string()
    };
    Err(format!(
        "pass `{}` declares {count} variants ({} keyword sets of sizes {}), more than the limit \
         of {MAX_VARIANTS_PER_PASS}; every variant is compiled and checked, so declare only the \
         keywords the shader tests, merge mutually exclusive keywords into one set, or move \
         always-on ones to `defines`",
        pass.name,
        sizes.len(),
        sizes.join(" x "),
    ))
}

/// Whether `name` is a valid keyword: UPPER_SNAKE_CASE ASCII (capital letters, digits and
/// underscores), starting with a capital letter or one underscore followed by one, as URP's
/// `_MAIN_LIGHT_SHADOWS` or `LIGHTMAP_ON`. `_` alone ("no keyword") is not a keyword.
pub fn is_valid_keyword(name: &str) -> bool {
    let body = name.strip_prefix('_').unwrap_or(name);
    body.starts_with(|c: char| c.is_ascii_uppercase())
        && body
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

/// The sorted, de-duplicated set of enabled keywords of one pass: equal sets are equal keys,
/// whatever order they were enabled in. Excludes `_` and the pass's always-on `defines`.
#[derive(Debug, Clone, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VariantKey(Vec<String>);

impl VariantKey {
    /// A key from keywords in any order; `_` entries are dropped.
    pub fn new<I, S>(keywords: I) -> VariantKey
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let set: BTreeSet<String> = keywords
            .into_iter()
            .map(Into::into)
            .filter(|k| k != "_")
            .collect();
        VariantKey(set.into_iter().collect())
    }

    /// The keywords, sorted.
    pub fn keywords(&self) -> &[String] {
        &self.0
    }

    /// Whether `keyword` is enabled.
    pub fn contains(&self, keyword: &str) -> bool {
        self.0.binary_search_by(|k| k.as_str().cmp(keyword)).is_ok()
    }
}

impl std::fmt::Display for VariantKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0.is_empty() {
            f.write_str("<no keywords>")
        } else {
            f.write_str(&self.0.join(" "))
        }
    }
}

impl PassDesc {
    /// The pass's keyword sets as they are enumerated: `multi_compile`, then
    /// `multi_compile_fragment`, then `shader_feature` sets, in declaration order. A
    /// single-keyword `shader_feature` set becomes `["_", K]` (Unity adds the "off" state); a
    /// single-keyword `multi_compile` set stays `[K]`, i.e. always on. Duplicate entries in a set
    /// are dropped.
    pub fn keyword_sets(&self) -> Vec<Vec<String>> {
        let k = &self.keywords;
        let dedup = |set: &Vec<String>| {
            let mut out: Vec<String> = Vec::with_capacity(set.len());
            for keyword in set {
                if !out.contains(keyword) {
                    out.push(keyword.clone());
                }
            }
            out
        };
        let mut sets: Vec<Vec<String>> = k
            .multi_compile
            .iter()
            .chain(&k.multi_compile_fragment)
            .map(dedup)
            .collect();
        for set in &k.shader_feature {
            let set = dedup(set);
            if set.len() == 1 && set[0] != "_" {
                sets.push(vec!["_".to_string(), set[0].clone()]);
            } else {
                sets.push(set);
            }
        }
        sets.retain(|s| !s.is_empty());
        sets
    }

    /// How many variants [`PassDesc::declared_variants`] returns at most: the product of the
    /// keyword sets' sizes (saturating at `u64::MAX`), computed without enumerating them.
    pub fn declared_variant_count(&self) -> u64 {
        self.keyword_sets()
            .iter()
            .fold(1u64, |n, set| n.saturating_mul(set.len() as u64))
    }

    /// Every variant the pass declares: the product of all its keyword sets, in a stable order.
    ///
    /// The order is lexicographic over the sets' entries, the first set varying slowest, so the
    /// first variant is every set's first entry (normally "no keywords"). A my_lit-like pass with
    /// `multi_compile = [["_", "_MAIN_LIGHT_SHADOWS", "_MAIN_LIGHT_SHADOWS_CASCADE"]]` and
    /// `multi_compile_fragment = [["_", "_SHADOWS_SOFT"]]` has 3 x 2 = 6 variants.
    pub fn declared_variants(&self) -> Vec<VariantKey> {
        let sets = self.keyword_sets();
        let mut variants = Vec::new();
        let mut seen = BTreeSet::new();
        let mut index = vec![0usize; sets.len()];
        loop {
            let key = VariantKey::new(sets.iter().zip(&index).map(|(set, &i)| set[i].as_str()));
            if seen.insert(key.clone()) {
                variants.push(key);
            }
            // Odometer step: the last set turns fastest.
            let mut digit = sets.len();
            loop {
                if digit == 0 {
                    return variants;
                }
                digit -= 1;
                index[digit] += 1;
                if index[digit] < sets[digit].len() {
                    break;
                }
                index[digit] = 0;
            }
        }
    }

    /// Every keyword named by any set (not `_`, not `defines`).
    pub fn declared_keywords(&self) -> BTreeSet<String> {
        let k = &self.keywords;
        k.multi_compile
            .iter()
            .chain(&k.multi_compile_fragment)
            .chain(&k.shader_feature)
            .flatten()
            .filter(|keyword| *keyword != "_")
            .cloned()
            .collect()
    }

    /// Keywords of `multi_compile_fragment` sets: they change only the fragment stage, so a
    /// renderer may share one vertex stage between variants that differ only in these.
    pub fn fragment_only_keywords(&self) -> BTreeSet<String> {
        self.keywords
            .multi_compile_fragment
            .iter()
            .flatten()
            .filter(|k| *k != "_")
            .cloned()
            .collect()
    }

    /// The variant drawn when `enabled` keywords are on (material keywords plus the pipeline's
    /// keywords): for each set, the first of its keywords that is enabled; otherwise `_` when the
    /// set has it, else the set's first entry (its default, counting as enabled). Keywords the
    /// pass does not declare are ignored.
    pub fn select_variant(&self, enabled: &BTreeSet<String>) -> VariantKey {
        let chosen = self.keyword_sets().into_iter().map(|set| {
            set.iter()
                .find(|k| *k != "_" && enabled.contains(*k))
                .or_else(|| set.iter().find(|k| *k == "_"))
                .unwrap_or(&set[0])
                .clone()
        });
        VariantKey::new(chosen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asset::{KeywordDecls, LightMode, RenderState};

    fn pass(keywords: KeywordDecls) -> PassDesc {
        PassDesc {
            name: "ForwardLit".into(),
            light_mode: LightMode::ForwardLit,
            source_path: None,
            source: String::new(),
            vertex_entry: "vertex".into(),
            fragment_entry: Some("fragment".into()),
            state: RenderState::default(),
            keywords,
        }
    }

    fn sets(s: &[&[&str]]) -> Vec<Vec<String>> {
        s.iter()
            .map(|set| set.iter().map(|k| k.to_string()).collect())
            .collect()
    }

    fn my_lit_keywords() -> KeywordDecls {
        KeywordDecls {
            multi_compile: sets(&[&["_", "_MAIN_LIGHT_SHADOWS", "_MAIN_LIGHT_SHADOWS_CASCADE"]]),
            multi_compile_fragment: sets(&[&["_", "_SHADOWS_SOFT"]]),
            shader_feature: vec![],
            defines: vec!["_SPECULAR_COLOR".into()],
        }
    }

    fn enabled(keywords: &[&str]) -> BTreeSet<String> {
        keywords.iter().map(|k| k.to_string()).collect()
    }

    #[test]
    fn my_lit_has_six_variants_in_stable_order() {
        let variants = pass(my_lit_keywords()).declared_variants();
        let names: Vec<String> = variants.iter().map(|v| v.to_string()).collect();
        assert_eq!(
            names,
            [
                "<no keywords>",
                "_SHADOWS_SOFT",
                "_MAIN_LIGHT_SHADOWS",
                "_MAIN_LIGHT_SHADOWS _SHADOWS_SOFT",
                "_MAIN_LIGHT_SHADOWS_CASCADE",
                "_MAIN_LIGHT_SHADOWS_CASCADE _SHADOWS_SOFT",
            ]
        );
    }

    #[test]
    fn shader_feature_adds_a_factor() {
        let mut keywords = my_lit_keywords();
        keywords.shader_feature = sets(&[&["_USE_RIM"]]);
        let p = pass(keywords);
        assert_eq!(p.declared_variants().len(), 12);
        assert!(p
            .declared_variants()
            .contains(&VariantKey::new(["_USE_RIM", "_SHADOWS_SOFT"])));
        assert_eq!(
            p.declared_keywords(),
            enabled(&[
                "_MAIN_LIGHT_SHADOWS",
                "_MAIN_LIGHT_SHADOWS_CASCADE",
                "_SHADOWS_SOFT",
                "_USE_RIM"
            ])
        );
    }

    #[test]
    fn single_multi_compile_keyword_is_always_on() {
        let p = pass(KeywordDecls {
            multi_compile: sets(&[&["_ALWAYS"]]),
            ..Default::default()
        });
        assert_eq!(p.declared_variants(), vec![VariantKey::new(["_ALWAYS"])]);
        assert_eq!(
            p.select_variant(&BTreeSet::new()),
            VariantKey::new(["_ALWAYS"])
        );
    }

    #[test]
    fn no_sets_is_one_empty_variant() {
        let p = pass(KeywordDecls::default());
        assert_eq!(p.declared_variants(), vec![VariantKey::default()]);
    }

    #[test]
    fn keyword_order_does_not_matter() {
        let a = VariantKey::new(["_SHADOWS_SOFT", "_MAIN_LIGHT_SHADOWS"]);
        let b = VariantKey::new([
            "_MAIN_LIGHT_SHADOWS",
            "_",
            "_SHADOWS_SOFT",
            "_MAIN_LIGHT_SHADOWS",
        ]);
        assert_eq!(a, b);
        assert!(a.contains("_SHADOWS_SOFT") && !a.contains("_"));
    }

    #[test]
    fn select_variant_picks_first_enabled_or_default() {
        let mut keywords = my_lit_keywords();
        keywords.shader_feature = sets(&[&["_A", "_B"]]);
        let p = pass(keywords);
        // Nothing enabled: `_` where a set has it, else the set's first entry.
        assert_eq!(p.select_variant(&BTreeSet::new()), VariantKey::new(["_A"]));
        // The first enabled keyword of a set wins; undeclared keywords are ignored.
        let key = p.select_variant(&enabled(&[
            "_MAIN_LIGHT_SHADOWS_CASCADE",
            "_MAIN_LIGHT_SHADOWS",
            "_B",
            "_UNDECLARED",
        ]));
        assert_eq!(key, VariantKey::new(["_MAIN_LIGHT_SHADOWS", "_B"]));
        assert!(p.declared_variants().contains(&key));
    }

    #[test]
    fn keyword_names() {
        for good in ["_MAIN_LIGHT_SHADOWS", "LIGHTMAP_ON", "_A1", "_USE_RIM_"] {
            assert!(is_valid_keyword(good), "{good}");
        }
        for bad in ["_", "", "__A", "_a", "Main", "1A", "_A-B", "A B"] {
            assert!(!is_valid_keyword(bad), "{bad}");
        }
    }
}
