"""The report's sections: each module turns typed inputs into its section's table data
(JSON-able dicts for the templates) and figures (key → PNG bytes); none computes a
result of another stage."""
