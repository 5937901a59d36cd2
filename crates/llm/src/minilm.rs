//! minilm
