# filled in by the scene implementation
