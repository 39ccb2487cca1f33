"""Check modules: each defines ``claims() -> list[paper_repro.ledger.Claim]``.

Every module in this package whose name does not start with ``_`` is run by
:func:`paper_repro.ledger.collect_claims`.  A module computes what it claims;
statuses come from those computations.
"""
