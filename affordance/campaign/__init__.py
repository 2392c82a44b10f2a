"""Campaigns: designs of episodes, run in parallel, resumable, into a slip-event dataset."""
