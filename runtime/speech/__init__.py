"""Speech: WAV and streamed audio through a grammar-constrained recogniser into word events."""
