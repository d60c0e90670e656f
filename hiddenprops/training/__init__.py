"""LoRA fine-tuning of a causal LM on the stacking dataset (extra ``[llm]``).  Importing this
package does not import torch."""
