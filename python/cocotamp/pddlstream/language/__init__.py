"""What a stream problem is: constants, formulas, stream adapters, infos."""
