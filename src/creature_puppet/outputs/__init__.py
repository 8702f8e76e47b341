"""Outputs: pictures, previews, exports and streams (the only stage that imports UI or plotting packages)."""
