"""The plans' JSON reports (a contract: keys are added, never renamed), planar and spatial."""
