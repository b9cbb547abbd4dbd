"""Independent checkers of dmgplan documents: they share no code with what they check."""
