"""Robot description files shipped with dhkin (D-H tables and generated URDFs)."""
