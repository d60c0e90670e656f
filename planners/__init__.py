"""Built-in planners of hiddenprops: rule-based, prompt-tuned LLM, LoRA fine-tuned LLM."""
