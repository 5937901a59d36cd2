//! The model's own chat template (`tokenizer.chat_template`, Jinja), rendered with
//! minijinja.

use crate::Chat;
use minijinja::{context, Environment};

/// A compiled chat template.
pub struct ChatTemplate {
    env: Environment<'static>,
    bos: String,
    eos: String,
}

/// ChatML, for files without a template.
const CHATML: &str = "{% for message in messages %}{{'<|im_start|>' + message['role'] + '\n' + message['content'] + '<|im_end|>' + '\n'}}{% endfor %}{% if add_generation_prompt %}{{ '<|im_start|>assistant\n' }}{% endif %}";

impl ChatTemplate {
    /// Compiles `source` (ChatML when absent).
    pub fn new(source: Option<String>, bos: String, eos: String) -> Result<ChatTemplate, String> {
        let mut env = Environment::new();
        env.set_unknown_method_callback(minijinja_contrib::pycompat::unknown_method_callback);
        env.add_function(
            "raise_exception",
            |msg: String| -> Result<String, minijinja::Error> {
                Err(minijinja::Error::new(
                    minijinja::ErrorKind::InvalidOperation,
                    msg,
                ))
            },
        );
        env.add_template_owned("chat", source.unwrap_or_else(|| CHATML.to_string()))
            .map_err(|e| format!("the chat template does not compile: {e}"))?;
        Ok(ChatTemplate { env, bos, eos })
    }

    /// The prompt text for `chat`: system and user turns, the generation prompt, and
    /// the assistant's prefix.
    pub fn render(&self, chat: &Chat) -> Result<String, String> {
        let mut messages = Vec::new();
        if let Some(s) = &chat.system {
            messages.push(context! {role => "system", content => s});
        }
        messages.push(context! {role => "user", content => &chat.user});
        let t = self.env.get_template("chat").map_err(|e| e.to_string())?;
        let text = t
            .render(context! {
                messages => messages,
                add_generation_prompt => true,
                bos_token => &self.bos,
                eos_token => &self.eos,
            })
            .map_err(|e| format!("the chat template failed: {e}"))?;
        Ok(text + &chat.assistant_prefix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chatml_with_system_and_prefix() {
        let t = ChatTemplate::new(None, String::new(), String::new()).unwrap();
        let chat = Chat::user("Where?")
            .with_system("Be brief.")
            .with_prefix("The answer is (");
        assert_eq!(
            t.render(&chat).unwrap(),
            "<|im_start|>system\nBe brief.<|im_end|>\n<|im_start|>user\nWhere?<|im_end|>\n<|im_start|>assistant\nThe answer is ("
        );
    }

    #[test]
    fn templates_that_raise_are_errors() {
        let t = ChatTemplate::new(
            Some("{{ raise_exception('no system role') }}".into()),
            String::new(),
            String::new(),
        )
        .unwrap();
        assert!(t
            .render(&Chat::user("x"))
            .unwrap_err()
            .contains("no system role"));
    }
}
