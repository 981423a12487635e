"""What people look at: the cross-check's report (report), its figures (plots) and the
off-screen videos (video).  The only modules that import matplotlib or a renderer.
"""
