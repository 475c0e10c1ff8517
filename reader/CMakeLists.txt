# filled in by the reader implementation
