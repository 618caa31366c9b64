"""Design work on top of the model: acceptance bands (``freqscoot check``) and
baseline-vs-variant comparison (``freqscoot compare``)."""
