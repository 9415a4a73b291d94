"""The chapters code labs: the learner computes, the calculators check."""
