"""Studies built on the analyses: friction characteristics and the paper's friction studies."""
