"""Reference trainer of HDCNet/TDCNet (tools/train.py): data readers, loss, training loop."""
