# filled in by the validator implementation
