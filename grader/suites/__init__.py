"""Hidden test suites, one package per lab.  Never copied into a sandbox."""
