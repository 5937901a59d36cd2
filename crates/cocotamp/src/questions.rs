//! Multiple-choice question sets with known answers, built from the Housekeep data
//! (for `cocotamp llm eval`). A surface question asks where an object is in a room:
//! the right option is the receptacle people rank highest there, the three wrong ones
//! receptacles of that room that most annotators call implausible for it. A room
//! question asks which room an object is in, over 15 curated pairs of Housekeep
//! classes and rooms (see `ROOM_FACTS`). Options are shuffled with the seed.

use llm::eval::Question;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use world::Housekeep;

/// Up to `n` surface questions and `n` room questions.
pub fn build(h: &Housekeep, n: usize, seed: u64) -> (Vec<Question>, Vec<Question>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut surfaces = surface_questions(h, &mut rng);
    surfaces.shuffle(&mut rng);
    surfaces.truncate(n);
    let mut rooms = room_questions(h, &mut rng);
    rooms.shuffle(&mut rng);
    rooms.truncate(n);
    (surfaces, rooms)
}

/// The options of a prior question (`cocotamp llm mcqa`): `given` if any, else the
/// receptacles of `room` in the Housekeep data, else its rooms.
pub fn options(
    h: &Housekeep,
    room: Option<&str>,
    given: &[String],
) -> Result<Vec<String>, crate::Error> {
    if !given.is_empty() {
        return Ok(given.to_vec());
    }
    let Some(room) = room else {
        return Ok(h.rooms().map(String::from).collect());
    };
    let recs: Vec<String> = h.receptacles(room).map(String::from).collect();
    if recs.is_empty() {
        let rooms: Vec<&str> = h.rooms().collect();
        return Err(crate::Error::Config(format!(
            "unknown room `{room}`: {}expected one of {} (or give --options)",
            crate::did_you_mean(room, &rooms),
            rooms.join(", ")
        )));
    }
    Ok(recs)
}

fn finish(
    object: &str,
    room: Option<&str>,
    right: &str,
    mut wrong: Vec<String>,
    rng: &mut ChaCha8Rng,
) -> Question {
    wrong.shuffle(rng);
    wrong.truncate(3);
    let mut options = wrong;
    options.push(right.to_string());
    options.shuffle(rng);
    let answer = options.iter().position(|o| o == right).expect("added");
    Question {
        object: object.to_string(),
        room: room.map(String::from),
        options,
        answer,
    }
}

fn surface_questions(h: &Housekeep, rng: &mut ChaCha8Rng) -> Vec<Question> {
    let mut out = Vec::new();
    for room in h.rooms() {
        for object in h.objects() {
            let dist = h.surface_distribution(room, object);
            let [(best, p1), (_, p2), ..] = dist[..] else {
                continue;
            };
            if p1 < 1.5 * p2 {
                continue; // no clear answer
            }
            let wrong: Vec<String> = h
                .receptacles(room)
                .filter(|r| {
                    h.entry(room, r, object)
                        .is_some_and(|e| e.dropped && e.implausible >= 8)
                })
                .map(String::from)
                .collect();
            if wrong.len() >= 3 {
                out.push(finish(object, Some(room), best, wrong, rng));
            }
        }
    }
    out
}

/// Room questions. The Housekeep annotations rank receptacles *given* a room, so they
/// do not say which room an object belongs in; these pairs, over Housekeep classes and
/// room types, are ones where the room is not in doubt, each with the rooms that are
/// also plausible (never used as wrong options).
const ROOM_FACTS: [(&str, &str, &[&str]); 15] = [
    (
        "toaster",
        "kitchen",
        &["pantry_room", "dining_room", "storage_room", "utility_room"],
    ),
    ("electric_toothbrush", "bathroom", &["bedroom"]),
    (
        "pillow",
        "bedroom",
        &["childs_room", "living_room", "television_room", "closet"],
    ),
    (
        "dumbbell",
        "exercise_room",
        &["garage", "storage_room", "playroom"],
    ),
    (
        "power_drill",
        "garage",
        &["utility_room", "storage_room", "closet"],
    ),
    (
        "stuffed_toy",
        "childs_room",
        &["playroom", "bedroom", "living_room"],
    ),
    ("hair_dryer", "bathroom", &["bedroom", "closet"]),
    (
        "stand_mixer",
        "kitchen",
        &["pantry_room", "dining_room", "storage_room"],
    ),
    (
        "laptop",
        "home_office",
        &["bedroom", "living_room", "television_room"],
    ),
    (
        "remote_control",
        "television_room",
        &["living_room", "bedroom", "playroom"],
    ),
    ("hair_conditioner", "bathroom", &["bedroom", "closet"]),
    (
        "skillet",
        "kitchen",
        &["pantry_room", "dining_room", "storage_room"],
    ),
    (
        "toy_vehicle",
        "playroom",
        &["childs_room", "living_room", "storage_room"],
    ),
    ("toothbrush_holder", "bathroom", &[]),
    (
        "keyboard",
        "home_office",
        &["bedroom", "television_room", "storage_room"],
    ),
];

fn room_questions(h: &Housekeep, rng: &mut ChaCha8Rng) -> Vec<Question> {
    let rooms: Vec<&str> = h.rooms().filter(|r| *r != "room").collect();
    ROOM_FACTS
        .iter()
        .map(|(object, right, plausible)| {
            let wrong: Vec<String> = rooms
                .iter()
                .filter(|r| *r != right && !plausible.contains(r))
                .map(|r| r.to_string())
                .collect();
            finish(object, None, right, wrong, rng)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn questions_have_four_options_and_a_clear_answer() {
        let h = Housekeep::embedded();
        let (s, r) = build(&h, 15, 0);
        assert_eq!(s.len(), 15);
        assert_eq!(r.len(), 15);
        let objects = h.objects();
        for q in &r {
            assert!(
                objects.contains(&q.object.as_str()),
                "{} is a Housekeep class",
                q.object
            );
            assert!(q.options.iter().all(|o| h.rooms().any(|r| r == o)));
        }
        for q in &s {
            assert_eq!(q.options.len(), 4);
            let room = q.room.as_deref().unwrap();
            let right = h.entry(room, &q.options[q.answer], &q.object).unwrap();
            assert!(!right.dropped);
            for (i, o) in q.options.iter().enumerate() {
                if i != q.answer {
                    assert!(h.entry(room, o, &q.object).unwrap().dropped);
                }
            }
        }
        assert_eq!(build(&h, 15, 0), (s, r), "same seed, same questions");
        // Answers are spread over the letters.
        let (s, _) = build(&h, 40, 1);
        let firsts = s.iter().filter(|q| q.answer == 0).count();
        assert!(firsts < 25, "{firsts}");
    }
}
