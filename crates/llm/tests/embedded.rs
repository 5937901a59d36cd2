//! The embedded backend on the real models (skipped, with a note, when
//! `scripts/fetch-models` has not been run; `.ci/run` runs it).

use llm::embedded::{EmbeddedModel, LoadOptions};
use llm::{Chat, Generation, LanguageModel};
use std::path::PathBuf;

fn model(file: &str) -> Option<EmbeddedModel> {
    let path: PathBuf = llm::models_dir().join(file);
    if !path.exists() {
        eprintln!("skipping: {} absent (scripts/fetch-models)", path.display());
        return None;
    }
    Some(EmbeddedModel::load(&path, &LoadOptions::default()).unwrap())
}

const QWEN: &str = "qwen2.5-coder-1.5b-instruct-q4_k_m.gguf";
const SMOLLM: &str = "SmolLM2-135M-Instruct.Q4_1.gguf";

#[test]
fn qwen_tokenizer_matches_the_reference_ids() {
    let Some(m) = model(QWEN) else { return };
    // Ids from Qwen2.5's own tokenizer.json.
    assert_eq!(m.encode("Hello world").unwrap(), vec![9707, 1879]);
    assert_eq!(
        m.encode("<|im_start|>user\n").unwrap(),
        vec![151644, 872, 198]
    );
    assert_eq!(m.encode("123").unwrap(), vec![16, 17, 18]);
    assert_eq!(m.decode(&[9707, 1879]).unwrap(), "Hello world");
}

#[test]
fn qwen_answers_a_household_question() {
    let Some(mut m) = model(QWEN) else { return };
    let chat = Chat::user(
        "Given a toaster is in the kitchen, predict the location of a toaster.\n\
         (A) bathtub\n(B) counter\n(C) bed\n(D) sofa\n\
         Return the letter that represents the location:",
    )
    .with_prefix("The answer is (");
    let letters: Vec<String> = ["A", "B", "C", "D"].map(String::from).to_vec();
    let lp = m.next_token_logprobs(&chat, &letters).unwrap();
    let best = (0..4).max_by(|&a, &b| lp[a].total_cmp(&lp[b])).unwrap();
    assert_eq!(best, 1, "{lp:?}");
    assert!(lp.iter().all(|&x| x <= 0.0));
    let text = m
        .generate(
            &Chat::user("Say just: hello"),
            &Generation {
                max_tokens: 8,
                ..Generation::default()
            },
        )
        .unwrap();
    assert!(text.to_lowercase().contains("hello"), "{text}");
}

#[test]
fn smollm_runs_and_scores_continuations() {
    let Some(mut m) = model(SMOLLM) else { return };
    let chat = Chat::user("Complete the sentence.")
        .with_prefix("A toaster in a kitchen is usually found on the");
    let lp = m
        .continuation_logprobs(&chat, &[" counter".into(), " bathtub".into()])
        .unwrap();
    assert!(lp[0] > lp[1], "{lp:?}");
    // Each continuation is scored from its own copy of the shared prompt state.
    let alone = m
        .continuation_logprobs(&chat, &[" bathtub".into()])
        .unwrap();
    assert!((alone[0] - lp[1]).abs() < 1e-4, "{alone:?} vs {lp:?}");
}

#[test]
fn minilm_embeddings_are_unit_length_and_meaningful() {
    use llm::Embedder;
    let dir = llm::models_dir().join("all-MiniLM-L6-v2");
    if !dir.join("model.safetensors").exists() {
        eprintln!("skipping: {} absent (scripts/fetch-models)", dir.display());
        return;
    }
    let mut m = llm::minilm::MiniLm::load(&dir).unwrap();
    let texts: Vec<String> = [
        "A toaster toasts slices of bread.",
        "A bread maker bakes loaves of bread.",
        "A shampoo cleans hair in the shower.",
    ]
    .map(String::from)
    .to_vec();
    let e = m.embed(&texts).unwrap();
    assert_eq!(e.len(), 3);
    assert_eq!(e[0].len(), 384);
    for v in &e {
        let n: f32 = v.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-4);
    }
    let near = llm::cosine(&e[0], &e[1]);
    let far = llm::cosine(&e[0], &e[2]);
    assert!(near > far + 0.1, "{near} vs {far}");
    // Batched and single embeddings agree (padding is masked out).
    let single = m.embed(&texts[2..]).unwrap();
    assert!(llm::cosine(&single[0], &e[2]) > 0.9999);
}

/// A GGUF file's content and the file, or `None` (with a note) where it is absent.
fn gguf(file: &str) -> Option<(candle_core::quantized::gguf_file::Content, std::fs::File)> {
    let path = llm::models_dir().join(file);
    if !path.exists() {
        eprintln!("skipping: {} absent (scripts/fetch-models)", path.display());
        return None;
    }
    let mut f = std::fs::File::open(&path).unwrap();
    let ct = candle_core::quantized::gguf_file::Content::read(&mut f).unwrap();
    Some((ct, f))
}

type Forward<'a> = Box<dyn FnMut(&candle_core::Tensor, usize) -> candle_core::Tensor + 'a>;

/// Whether our decoder on `file` gives `theirs`'s logits bit for bit, on a whole
/// prompt and token by token after it.
fn matches_candle(file: &str, arch: llm::decoder::Arch, mut theirs: Forward) {
    use candle_core::{Device, Tensor};
    let dev = Device::Cpu;
    let (ct, mut f) = gguf(file).unwrap();
    let mut ours = llm::decoder::Decoder::from_gguf(arch, ct, &mut f, &dev).unwrap();
    let m = model(file).unwrap();
    let surfaces: Vec<String> = ["counter", "sink", "bottom cabinet", "table", "shelf"]
        .map(String::from)
        .to_vec();
    let ids = m
        .chat_ids(&llm::prompts::surface_question(
            "toaster", "kitchen", &surfaces,
        ))
        .unwrap();
    let logits = |x: Tensor| -> Vec<f32> { x.squeeze(0).unwrap().to_vec1().unwrap() };
    let x = Tensor::new(ids.as_slice(), &dev)
        .unwrap()
        .unsqueeze(0)
        .unwrap();
    let a = logits(ours.forward(&x, 0).unwrap());
    let b = logits(theirs(&x, 0));
    assert!(a.len() > 1000 && a.len() == b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    for (k, &tok) in [16u32, 17, 18].iter().enumerate() {
        let x = Tensor::new(&[tok], &dev).unwrap().unsqueeze(0).unwrap();
        let a = logits(ours.forward(&x, ids.len() + k).unwrap());
        let b = logits(theirs(&x, ids.len() + k));
        assert!(
            a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "step {k}"
        );
    }
}

/// The tiled forward pass (`llm::decoder`) on Qwen2 gives candle's `quantized_qwen2`
/// logits bit for bit, so answers cached by either are the same answers.
#[test]
fn tiled_qwen2_matches_candle_bit_for_bit() {
    use candle_transformers::models::quantized_qwen2::ModelWeights;
    let Some((ct, mut f)) = gguf(QWEN) else {
        return;
    };
    let mut candle = ModelWeights::from_gguf(ct, &mut f, &candle_core::Device::Cpu).unwrap();
    let forward: Forward = Box::new(move |x, pos| candle.forward(x, pos).unwrap());
    matches_candle(QWEN, llm::decoder::Arch::Qwen2, forward);
}

/// The same on a Llama file (SmolLM2) against candle's `quantized_llama`.
#[test]
fn llama_decoder_matches_candle_bit_for_bit() {
    use candle_transformers::models::quantized_llama::ModelWeights;
    let Some((ct, mut f)) = gguf(SMOLLM) else {
        return;
    };
    let mut candle = ModelWeights::from_gguf(ct, &mut f, &candle_core::Device::Cpu).unwrap();
    let forward: Forward = Box::new(move |x, pos| candle.forward(x, pos).unwrap());
    matches_candle(SMOLLM, llm::decoder::Arch::Llama, forward);
}

/// Whether `reused` (with whatever it has cached) gives the same next-token
/// distribution after `chat`, bit for bit, as `fresh` from an empty cache.
fn same_as_fresh(reused: &mut EmbeddedModel, fresh: &mut EmbeddedModel, chat: &Chat) -> bool {
    let x = reused.next_token_distribution(chat).unwrap();
    fresh.clear_cache();
    let y = fresh.next_token_distribution(chat).unwrap();
    x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits())
}

/// LGBU asks about rooms and about surfaces by turns: each prompt starts from the
/// earlier prompt that shares the most with it (the one of its kind, parked while the
/// other kind ran), and gets the same bits as from scratch. The parking is the same
/// code for every architecture (prefix reuse itself is checked on both files below),
/// so the small model runs it: on Qwen it took most of a minute of CI.
#[test]
fn alternating_questions_start_from_the_parked_prompt_of_their_kind() {
    let Some(mut reused) = model(SMOLLM) else {
        return;
    };
    let mut fresh = model(SMOLLM).unwrap();
    let update = |belief: &[(&str, f64)], visibility: f64| {
        llm::prompts::lgbu(&llm::prompts::LgbuObservation {
            object: "toaster".into(),
            belief: belief.iter().map(|(l, p)| (l.to_string(), *p)).collect(),
            location: "counter in the kitchen".into(),
            visibility,
            found: false,
            co_detected: vec!["kettle".into()],
            options: belief.iter().map(|(l, _)| l.to_string()).collect(),
        })
    };
    let rooms = [
        ("kitchen", 0.4),
        ("bathroom", 0.3),
        ("bedroom", 0.2),
        ("garage", 0.1),
    ];
    let surfaces = [("counter", 0.5), ("sink", 0.3), ("cabinet", 0.2)];
    let chats = [
        update(&rooms, 0.85),
        update(&surfaces, 0.85),
        update(&rooms, 0.6),
        update(&surfaces, 0.6),
    ];
    let ids: Vec<Vec<u32>> = chats.iter().map(|c| reused.chat_ids(c).unwrap()).collect();
    let common = |a: &[u32], b: &[u32]| a.iter().zip(b).take_while(|(x, y)| x == y).count();
    let mut before = 0;
    for (i, chat) in chats.iter().enumerate() {
        assert!(
            same_as_fresh(&mut reused, &mut fresh, chat),
            "prompt {i} differs after reuse"
        );
        let now = reused.reuse_stats().reused_tokens;
        if i >= 2 {
            let just_before = common(&ids[i - 1], &ids[i]);
            assert!(
                now - before > just_before,
                "prompt {i}: {} reused, {just_before} shared with the one before",
                now - before
            );
        }
        before = now;
    }
}

/// A prompt that shares a prefix with the one before reuses its keys and values, and
/// gets the same log-probabilities, bit for bit, as the same prompt run from scratch:
/// rotations of one question, another question, the same prompt again (one new token)
/// and a prompt that extends the one before.
#[test]
fn prefix_reuse_gives_the_same_distribution_bit_for_bit() {
    prefix_reuse_is_exact(QWEN);
}

#[test]
fn prefix_reuse_on_a_llama_file_gives_the_same_distribution_bit_for_bit() {
    prefix_reuse_is_exact(SMOLLM);
}

/// Prompts that share stems, run on one model after the other, give the bits of a
/// fresh run each, and the stems were reused.
fn prefix_reuse_is_exact(file: &str) {
    let Some(mut reused) = model(file) else {
        return;
    };
    let mut fresh = model(file).unwrap();
    let opts = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let a = opts(&["counter", "sink", "bottom cabinet", "table"]);
    let b = opts(&["sink", "bottom cabinet", "table", "counter"]);
    let rooms = opts(&["kitchen", "bathroom", "bedroom", "living room", "garage"]);
    let extended = llm::prompts::surface_question("toaster", "kitchen", &a)
        .with_prefix("The answer is (B) because");
    let chats = [
        llm::prompts::surface_question("toaster", "kitchen", &a),
        llm::prompts::surface_question("toaster", "kitchen", &b),
        llm::prompts::room_question("toaster", &rooms),
        llm::prompts::room_question("toaster", &rooms),
        llm::prompts::surface_question("toaster", "kitchen", &a),
        extended,
        llm::prompts::surface_question("toaster", "kitchen", &a).with_prefix("The answer is ((B"),
        llm::prompts::surface_question("toaster", "kitchen", &a).with_prefix("The answer is ((B)"),
    ];
    for (i, chat) in chats.iter().enumerate() {
        assert!(
            same_as_fresh(&mut reused, &mut fresh, chat),
            "prompt {i} differs after reuse"
        );
    }
    // The rotation reused its stem; the fresh model reused nothing.
    let (r, f) = (reused.reuse_stats(), fresh.reuse_stats());
    assert!(r.reused_tokens > 50, "{r:?}");
    assert_eq!(f.reused_tokens, 0);
    assert_eq!(r.prompt_tokens, f.prompt_tokens);
}

/// The model's CPU threads split the weight rows among them, never a sum, so every
/// number of threads gives the same bits (and a study's records do not depend on
/// `--threads`): an LGBU prompt long enough for several row tiles per thread, on both
/// architectures.
#[test]
fn any_number_of_threads_gives_the_same_distribution_bit_for_bit() {
    for file in [QWEN, SMOLLM] {
        let Some(mut one) = model(file) else { return };
        let path = llm::models_dir().join(file);
        let mut three = EmbeddedModel::load(&path, &LoadOptions { threads: 3 }).unwrap();
        let chat = llm::prompts::lgbu(&llm::prompts::LgbuObservation {
            object: "toaster".into(),
            belief: vec![("kitchen".into(), 0.6), ("garage".into(), 0.4)],
            location: "counter in the kitchen".into(),
            visibility: 0.7,
            found: false,
            co_detected: vec!["kettle".into(), "mug".into()],
            options: vec!["kitchen".into(), "garage".into()],
        });
        let (x, y) = (
            one.next_token_distribution(&chat).unwrap(),
            three.next_token_distribution(&chat).unwrap(),
        );
        assert_eq!(x.len(), y.len());
        assert!(
            x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{file}: threads change the distribution"
        );
    }
}
