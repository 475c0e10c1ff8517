# filled in by the viewer implementation
