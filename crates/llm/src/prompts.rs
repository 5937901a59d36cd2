//! Every prompt, in one place: MCQA over rooms and surfaces (the CoCo-TAMP paper's appendix B),
//! cloze sentences, descriptions (appendix E), the correlation toggler (appendix G)
//! and LGBU (appendix J). Housekeep names are shown with spaces (`bottom cabinet`).

use crate::Chat;

/// Option letters.
pub const LETTERS: &str = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";

/// The system prompt of every multiple-choice question.
pub const MCQA_SYSTEM: &str = "You answer multiple-choice questions about where objects are usually found in a typical home. Use common sense and answer with the letter of the most likely option.";

/// The start of the answer, so that the next token is a letter.
pub const ANSWER_PREFIX: &str = "The answer is (";

/// A Housekeep name as words.
pub fn words(name: &str) -> String {
    name.replace('_', " ")
}

/// The letter of option `i`.
pub fn letter(i: usize) -> String {
    LETTERS[i..=i].to_string()
}

fn options_text(options: &[String]) -> String {
    options
        .iter()
        .enumerate()
        .map(|(i, o)| format!("- ({}) {}\n", letter(i), words(o)))
        .collect()
}

fn mcqa(user: String) -> Chat {
    Chat::user(user)
        .with_system(MCQA_SYSTEM)
        .with_prefix(ANSWER_PREFIX)
}

/// Appendix B: where in `room` is `object`, over that room's surfaces.
pub fn surface_question(object: &str, room: &str, surfaces: &[String]) -> Chat {
    let (o, r) = (words(object), words(room));
    mcqa(format!(
        "Given a {o} is in the {r}, predict the location of a {o}.\n\n{}\nReturn the letter that represents the location:",
        options_text(surfaces)
    ))
}

/// Which room of the house is `object` in, over the house's rooms.
pub fn room_question(object: &str, rooms: &[String]) -> Chat {
    let o = words(object);
    mcqa(format!(
        "Given a {o} is somewhere in a house, predict the room of the {o}.\n\n{}\nReturn the letter that represents the room:",
        options_text(rooms)
    ))
}

/// Cloze stem and continuations for the surfaces of a room.
pub fn surface_cloze(object: &str, room: &str, surfaces: &[String]) -> (Chat, Vec<String>) {
    let stem = format!(
        "In a typical home, a {} in the {} is usually found on the",
        words(object),
        words(room)
    );
    cloze(stem, surfaces)
}

/// Cloze stem and continuations for the rooms of a house.
pub fn room_cloze(object: &str, rooms: &[String]) -> (Chat, Vec<String>) {
    let stem = format!(
        "In a typical home, a {} is usually found in the",
        words(object)
    );
    cloze(stem, rooms)
}

fn cloze(stem: String, options: &[String]) -> (Chat, Vec<String>) {
    let chat = Chat::user("Complete the sentence with the most likely place.").with_prefix(stem);
    let conts = options.iter().map(|o| format!(" {}.", words(o))).collect();
    (chat, conts)
}

/// Appendix E: the description of an object class.
pub fn description(object: &str) -> Chat {
    Chat::user(format!(
        "Explain the common use of a {} in three sentences.",
        words(object)
    ))
}

/// Appendix G: is the class spread throughout a house? Read as p(True) vs p(False).
pub fn toggler(object: &str) -> Chat {
    Chat::user(format!("The following is the object: {}", words(object))).with_system(
        "You will be given an object that commonly appears in a typical household environment. Using common sense, determine if the object tends to be distributed throughout a typical household, such as doorknobs and light switches. Answer True or False.",
    )
}

/// The candidates of the toggler's answer.
pub fn toggler_candidates() -> Vec<String> {
    vec!["True".into(), "False".into()]
}

/// What LGBU is told about one observation (appendix J).
#[derive(Clone, Debug, PartialEq)]
pub struct LgbuObservation {
    /// The target class.
    pub object: String,
    /// The current belief, as (location, probability).
    pub belief: Vec<(String, f64)>,
    /// The location just inspected.
    pub location: String,
    /// Visibility in [0, 1].
    pub visibility: f64,
    /// Whether the target was found.
    pub found: bool,
    /// Other objects found there.
    pub co_detected: Vec<String>,
    /// The options of the answer.
    pub options: Vec<String>,
}

/// Appendix J: the belief-update prompt.
pub fn lgbu(obs: &LgbuObservation) -> Chat {
    let belief: Vec<String> = obs
        .belief
        .iter()
        .map(|(l, p)| format!("{}: {p:.2}", words(l)))
        .collect();
    let co = if obs.co_detected.is_empty() {
        "none".to_string()
    } else {
        obs.co_detected
            .iter()
            .map(|c| words(c))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let o = words(&obs.object);
    let user = format!(
        "- Current belief about {o}: {}\n- observation_location: {}\n- visibility: {:.2}\n- result: {}\n- co_detected: {co}\n\nGiven this information, where is {o} most likely to be?\n{}",
        belief.join(", "),
        words(&obs.location),
        obs.visibility,
        if obs.found { "found" } else { "not found" },
        options_text(&obs.options)
    );
    Chat::user(user)
        .with_system(
            "You will receive:\n- Current belief about where an object might be located.\n- observation_location: the location that was just inspected.\n- visibility: how much of the location was visible. 0 means not visible at all, 1 means fully visible.\n- result: whether the object was found there.\n- co_detected: other objects found at the same location.\n\nBased on this information and common sense, predict where the object is most likely to be now. Choose the most likely location from the given options.",
        )
        .with_prefix(ANSWER_PREFIX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_appendix_b_prompt() {
        let c = surface_question(
            "toaster",
            "kitchen",
            &["dishwasher".into(), "bottom_cabinet".into()],
        );
        assert_eq!(
            c.user,
            "Given a toaster is in the kitchen, predict the location of a toaster.\n\n- (A) dishwasher\n- (B) bottom cabinet\n\nReturn the letter that represents the location:"
        );
        assert_eq!(c.assistant_prefix, "The answer is (");
        let (chat, conts) = surface_cloze("toaster", "kitchen", &["counter".into()]);
        assert!(chat.assistant_prefix.ends_with("found on the"));
        assert_eq!(conts, vec![" counter.".to_string()]);
    }

    #[test]
    fn lgbu_lists_what_was_seen() {
        let c = lgbu(&LgbuObservation {
            object: "mug".into(),
            belief: vec![
                ("kitchen/counter".into(), 0.6),
                ("kitchen/table".into(), 0.4),
            ],
            location: "kitchen/counter".into(),
            visibility: 0.8,
            found: false,
            co_detected: vec!["coffee_maker".into()],
            options: vec!["kitchen/counter".into(), "kitchen/table".into()],
        });
        assert!(c.user.contains("- result: not found"));
        assert!(c.user.contains("co_detected: coffee maker"));
        assert!(c.user.contains("(B) kitchen/table"));
    }
}
