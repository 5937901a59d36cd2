//! "Did you mean …?" for names a user types: PDDL objects, predicates and types, and
//! the application's methods and rooms.

/// ``did you mean `NAME`? `` for the name in `names` closest to `s`, or nothing when
/// none is near (within a third of `s`'s length in edits).
pub fn did_you_mean(s: &str, names: &[&str]) -> String {
    closest(s, names).map_or_else(String::new, |n| format!("did you mean `{n}`? "))
}

/// The name in `names` within a third of `s`'s length in edits of it, if one is.
/// Of names equally near, the first in `names`.
pub fn closest<'a>(s: &str, names: &[&'a str]) -> Option<&'a str> {
    let best = names.iter().min_by_key(|n| edits(s, n))?;
    (edits(s, best) <= s.chars().count().div_ceil(3)).then_some(*best)
}

/// Levenshtein distance.
fn edits(a: &str, b: &str) -> usize {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_near_name_is_suggested_and_a_far_one_is_not() {
        let rooms = ["kitchen", "bedroom", "living_room"];
        assert_eq!(did_you_mean("kitchn", &rooms), "did you mean `kitchen`? ");
        assert_eq!(did_you_mean("garage", &rooms), "");
        assert_eq!(edits("kitten", "sitting"), 3);
    }
}
