"""The plant, the design and the reference as exact data: the model every product shares."""
