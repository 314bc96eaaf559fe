"""The paper's three levels for Valkyrie: ``joint`` (500 Hz), ``stability`` (25 Hz), ``planning`` (0.5 Hz)."""
