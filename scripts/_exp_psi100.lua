local kick = import "inwalk_kick"
kick.K = 500
kick.psi0 = 100
