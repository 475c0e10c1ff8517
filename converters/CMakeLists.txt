# filled in by the converters implementation
