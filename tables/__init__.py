"""The suites (`<name>.yaml`), the papers' numbers they cite (`paper_*.csv`) and the measured speeds the cost
estimate reads: package data, read by irlbench.suite.specs (suites) and irlbench.suite.cost (speeds). The
tables, figures and reports generated from runs are written under the working directory's tables/, not here."""
